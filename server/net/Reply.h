#pragma once

// An HTTP answer without Beast: what the routes (ApiRoutes, StaticFiles) decide, and the
// network layer (HttpServer.cpp) sends.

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
    static Reply error(int status, std::string_view code, std::string_view message);
};

} // namespace glyphcast::net