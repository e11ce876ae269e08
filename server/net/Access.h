#pragma once

// Who may use the server (docs/DEPLOY.md): the access token (from the Authorization header or
// the query), the session cookie a page's token is exchanged for, the Host check against DNS
// rebinding when bound to loopback, and the Origin check for browsers. No Beast: requests come
// as their header values. Safe from any thread.

#include <chrono>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace glyphcast::net {

class Access {
public:
    using Clock = std::chrono::steady_clock;
    static constexpr std::chrono::hours kSessionLifetime{12};
    static constexpr std::size_t kMaxSessions = 4096;  // past it the oldest session goes

    // `token`: nullopt, no authentication; `bind`: the listen address ("127.0.0.1", "::1", ...).
    Access(std::optional<std::string> token, std::vector<std::string> allowOrigins, std::string bind);

    // The cookie's name (one a port, so two servers on one host do not overwrite each other's).
    void setCookieName(std::string name) { cookieName_ = std::move(name); }
    const std::string& cookieName() const { return cookieName_; }
    bool tokenRequired() const { return token_.has_value(); }

    // DNS rebinding: a page on evil.example that resolves to 127.0.0.1 still sends its own
    // Host. On loopback only literal loopback addresses, "localhost" (and the allowed origins'
    // hosts) are served; bound to a network interface, the token guards it.
    bool hostAllowed(std::string_view host) const;
    // Browsers send Origin on WebSocket handshakes and cross-site requests; other clients (the
    // load test) may not.
    bool originAllowed(std::string_view origin, std::string_view host) const;

    // What a request presents: the token in the Authorization header ("Bearer T") or the query
    // (?token=T), else a live session cookie. Valid too when the server needs no token; Wrong
    // only for a wrong token (a cookie that is no live session counts as none).
    enum class Credential { Absent, Valid, Wrong };
    Credential check(std::string_view authorization, std::string_view target, std::string_view cookieHeader, Clock::time_point now = Clock::now()) const;
    bool tokenValid(const std::optional<std::string>& presented) const;  // the token itself (a hello's)

    // The cookie a valid ?token= is exchanged for: a random session value, not the token, so
    // that other services on the host (cookies ignore the port) learn nothing they can use
    // here; it lapses after kSessionLifetime. The Set-Cookie header's value.
    std::string openSession(Clock::time_point now = Clock::now());

private:
    bool sessionValid(std::string_view value, Clock::time_point now) const;

    std::optional<std::string> token_;
    std::vector<std::string> allowOrigins_;
    bool loopback_;
    std::string cookieName_;
    mutable std::mutex mutex_;
    std::map<std::string, Clock::time_point> sessions_;  // value -> when it lapses
};

} // namespace glyphcast::net
