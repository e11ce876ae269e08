#include "server/net/Access.h"

#include "server/net/HttpText.h"

namespace glyphcast::net {

Access::Access(std::optional<std::string> token, std::vector<std::string> allowOrigins, std::string bind)
    : token_(std::move(token)), allowOrigins_(std::move(allowOrigins)), loopback_(isLoopbackName(hostName(bind))) {}

bool Access::hostAllowed(std::string_view host) const {
    if (!loopback_) return true;
    const std::string name = hostName(host);
    if (isLoopbackName(name)) return true;
    for (const std::string& o : allowOrigins_)
        if (hostName(o) == name) return true;
    return false;
}

bool Access::originAllowed(std::string_view origin, std::string_view host) const {
    if (origin.empty()) return true;
    if (origin == "http://" + std::string(host) || origin == "https://" + std::string(host)) return true;
    for (const std::string& o : allowOrigins_)
        if (origin == o) return true;
    return false;
}

std::optional<std::string> Access::presentedToken(std::string_view authorization, std::string_view target, std::string_view cookieHeader) const {
    if (authorization.starts_with("Bearer ")) return std::string(authorization.substr(7));
    if (auto q = queryParam(target, "token")) return q;
    if (auto c = cookie(cookieHeader, cookieName_)) return c;
    return std::nullopt;
}

bool Access::tokenValid(const std::optional<std::string>& presented) const { return !token_ || (presented && sameToken(*presented, *token_)); }

} // namespace glyphcast::net