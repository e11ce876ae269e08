#include "server/net/Reply.h"

#include "server/net/HttpText.h"

namespace glyphcast::net {

Reply Reply::json(std::string body) {
    Reply r;
    r.cacheControl = "no-store";
    r.body = std::move(body);
    return r;
}

Reply Reply::error(protocol::ErrorCode code, std::string_view message) {
    Reply r;
    r.status = protocol::httpStatus(code);
    r.body = errorJson(code, message);
    return r;
}

} // namespace glyphcast::net