#pragma once

// An HTTP answer without Beast: what the routes (ApiRoutes, StaticFiles) decide, and the
// network layer (HttpServer.cpp) sends.

#include "protocol/Errors.h"

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace glyphcast::net {

enum class Method { Get, Head, Post, Delete, Other };

struct Reply {
    int status = 200;
    std::string contentType = "application/json";
    std::string cacheControl;  // none when empty
    std::vector<std::pair<std::string, std::string>> headers;
    std::string body;
    // A file's body is not sent in answer to HEAD (its length still is).
    bool fileBody = false;

    static Reply json(std::string body);  // 200, no-store
    static Reply error(protocol::ErrorCode code, std::string_view message);  // its status, its JSON body
    static Reply error(const protocol::Error& e) { return error(e.code, e.message); }
};

} // namespace glyphcast::net