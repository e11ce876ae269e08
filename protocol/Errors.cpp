#include "protocol/Errors.h"

namespace glyphcast::protocol {

std::string_view errorCodeName(ErrorCode code) {
    switch (code) {
    case ErrorCode::BadJson: return "bad_json";
    case ErrorCode::BadMessage: return "bad_message";
    case ErrorCode::UnknownType: return "unknown_type";
    case ErrorCode::TooLarge: return "too_large";
    case ErrorCode::Unauthorized: return "unauthorized";
    case ErrorCode::UnknownDataset: return "unknown_dataset";
    case ErrorCode::Unavailable: return "unavailable";
    case ErrorCode::Internal: return "internal";
    case ErrorCode::BadRequest: return "bad_request";
    case ErrorCode::Forbidden: return "forbidden";
    case ErrorCode::NotFound: return "not_found";
    case ErrorCode::MethodNotAllowed: return "method_not_allowed";
    case ErrorCode::NotFinished: return "not_finished";
    case ErrorCode::QueueFull: return "queue_full";
    }
    return "internal";
}

int httpStatus(ErrorCode code) {
    switch (code) {
    case ErrorCode::BadJson:
    case ErrorCode::BadMessage:
    case ErrorCode::UnknownType:
    case ErrorCode::BadRequest: return 400;
    case ErrorCode::Unauthorized: return 401;
    case ErrorCode::Forbidden: return 403;
    case ErrorCode::UnknownDataset:
    case ErrorCode::NotFound: return 404;
    case ErrorCode::MethodNotAllowed: return 405;
    case ErrorCode::NotFinished: return 409;
    case ErrorCode::TooLarge: return 413;
    case ErrorCode::Internal: return 500;
    case ErrorCode::Unavailable:
    case ErrorCode::QueueFull: return 503;
    }
    return 500;
}

} // namespace glyphcast::protocol
