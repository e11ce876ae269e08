#pragma once

// Who may use the server (docs/DEPLOY.md): the access token (from the Authorization header,
// the query, or the cookie it is exchanged for), the Host check against DNS rebinding when
// bound to loopback, and the Origin check for browsers. No Beast: requests come as their
// header values.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace glyphcast::net {

class Access {
public:
    // `token`: nullopt, no authentication; `bind`: the listen address.
    Access(std::optional<std::string> token, std::vector<std::string> allowOrigins, std::string bind);

    // The cookie a page's token is exchanged for (one a port, so two servers on one host do not
    // overwrite each other's).
    void setCookieName(std::string name) { cookieName_ = std::move(name); }
    const std::string& cookieName() const { return cookieName_; }
    bool tokenRequired() const { return token_.has_value(); }

    // DNS rebinding: a page on evil.example that resolves to 127.0.0.1 still sends its own
    // Host. On loopback only loopback names (and the allowed origins' hosts) are served; bound
    // to a network interface, the token guards it.
    bool hostAllowed(std::string_view host) const;
    // Browsers send Origin on WebSocket handshakes and cross-site requests; other clients (the
    // load test) may not.
    bool originAllowed(std::string_view origin, std::string_view host) const;
    // The token a request carries, from (in order) the Authorization header, the query, the cookie.
    std::optional<std::string> presentedToken(std::string_view authorization, std::string_view target, std::string_view cookieHeader) const;
    bool tokenValid(const std::optional<std::string>& presented) const;

private:
    std::optional<std::string> token_;
    std::vector<std::string> allowOrigins_;
    bool loopback_;
    std::string cookieName_;
};

} // namespace glyphcast::net