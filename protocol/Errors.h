#pragma once

// Every error the server sends, by the code it sends it under: on the socket as
// {"type":"error","code":...,"message":...} (docs/PROTOCOL.md), over HTTP as
// {"error":{"code":...,"message":...}} with the status httpStatus gives. One list for both, so
// a refusal made below the network layer (a bad API request, a full queue) carries its code up
// instead of a string and a number chosen again at each place.
//
// Not here: data::DataError, a loader's account of what is wrong in a file (source, place,
// reason); where one reaches a client it is sent as one of these.

#include <string>
#include <string_view>

namespace glyphcast::protocol {

enum class ErrorCode {
    // The socket's.
    BadJson,      // not JSON, or not an object
    BadMessage,   // a field is missing, of the wrong type, out of range, or unknown
    UnknownType,  // "type" names no message
    // Both.
    TooLarge,        // a message or request over its limit
    Unauthorized,    // no token, or the wrong one
    UnknownDataset,  // names a data set the server does not hold
    Unavailable,     // the server cannot do it now (loading, shutting down, too many sessions)
    Internal,        // a failure on the server's side (rendering, encoding, disk)
    // The HTTP API's.
    BadRequest,        // a request body or query the API cannot take
    Forbidden,         // Host or Origin not allowed
    NotFound,          // no such file, API, job or frame
    MethodNotAllowed,  // the path exists, not with this method
    NotFinished,       // a job's archive asked for before the job finished
    QueueFull,         // the still or job queue is full: try again later
};

std::string_view errorCodeName(ErrorCode code);  // its wire spelling: "bad_json", "queue_full", ...
int httpStatus(ErrorCode code);                  // 400, 401, 403, 404, 405, 409, 413, 500, 503

struct Error {
    ErrorCode code = ErrorCode::BadMessage;
    std::string message;  // for a person: what was wrong, and what would be right
};

} // namespace glyphcast::protocol
