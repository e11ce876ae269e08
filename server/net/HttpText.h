#pragma once

// Pieces of HTTP requests and answers that need no Beast: the target's path and query, cookies,
// host names, content types, the JSON error body. Network layer only.

#include "protocol/Errors.h"

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace glyphcast::net {

// %XX escapes; '+' is a space only in query strings.
std::string percentDecode(std::string_view s, bool plusIsSpace = false);
// The path of a request target (without the query).
std::string_view targetPath(std::string_view target);
// A query parameter of a request target, decoded; "" when present without a value.
std::optional<std::string> queryParam(std::string_view target, std::string_view name);
// A cookie of a Cookie header.
std::optional<std::string> cookie(std::string_view header, std::string_view name);
// Equal tokens, in time that depends only on the length.
bool sameToken(std::string_view a, std::string_view b);
// The host name of a Host header or an origin URL, lower case, without port or brackets.
std::string hostName(std::string_view hostPort);
// Only literal loopback addresses (127.0.0.0/8 as a dotted quad, ::1) and "localhost": a name
// that merely starts with "127." is somebody's DNS.
bool isLoopbackName(const std::string& host);
// Where to send a browser back to `path` on this server: the path with one leading slash, so
// that "//evil.example/" cannot become a redirect to another site.
std::string localRedirect(std::string_view path);
// The Content-Type of a web client file, by its extension.
std::string contentType(const std::filesystem::path& p);
// {"error":{"code":..., "message":...}}, as every refusal of the HTTP API is worded.
std::string errorJson(protocol::ErrorCode code, std::string_view message);

} // namespace glyphcast::net