#include "server/net/Access.h"

#include "server/net/HttpText.h"

#include <algorithm>
#include <random>

namespace glyphcast::net {
namespace {

// The listen address as isLoopbackName takes it: "[::1]" and "::1" alike.
std::string bareAddress(std::string bind) {
    if (bind.size() > 2 && bind.front() == '[' && bind.back() == ']') bind = bind.substr(1, bind.size() - 2);
    for (char& c : bind) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return bind;
}

std::string randomSessionValue() {
    std::random_device entropy;  // the kernel's CSPRNG on Linux
    static constexpr char kHex[] = "0123456789abcdef";
    std::string value;
    for (int i = 0; i < 8; ++i) {
        std::uint32_t r = entropy();
        for (int k = 0; k < 8; ++k, r >>= 4) value += kHex[r & 15u];
    }
    return value;  // 256 bits
}

} // namespace

Access::Access(std::optional<std::string> token, std::vector<std::string> allowOrigins, std::string bind)
    : token_(std::move(token)), allowOrigins_(std::move(allowOrigins)), loopback_(isLoopbackName(bareAddress(std::move(bind)))) {}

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

Access::Credential Access::check(std::string_view authorization, std::string_view target, std::string_view cookieHeader, Clock::time_point now) const {
    std::optional<std::string> presented;
    if (authorization.starts_with("Bearer ")) presented = std::string(authorization.substr(7));
    else presented = queryParam(target, "token");
    if (presented) return tokenValid(presented) ? Credential::Valid : Credential::Wrong;
    if (!token_) return Credential::Valid;
    // A cookie that is no live session (lapsed, or from before a restart) is no credential: the
    // socket's hello may still carry the token.
    if (auto c = cookie(cookieHeader, cookieName_); c && sessionValid(*c, now)) return Credential::Valid;
    return Credential::Absent;
}

bool Access::tokenValid(const std::optional<std::string>& presented) const { return !token_ || (presented && sameToken(*presented, *token_)); }

std::string Access::openSession(Clock::time_point now) {
    std::string value = randomSessionValue();
    {
        std::lock_guard lock(mutex_);
        std::erase_if(sessions_, [&](const auto& s) { return s.second <= now; });
        while (sessions_.size() >= kMaxSessions)
            sessions_.erase(std::min_element(sessions_.begin(), sessions_.end(), [](const auto& a, const auto& b) { return a.second < b.second; }));
        sessions_[value] = now + kSessionLifetime;
    }
    const long seconds = std::chrono::duration_cast<std::chrono::seconds>(kSessionLifetime).count();
    return cookieName_ + "=" + value + "; HttpOnly; SameSite=Strict; Path=/; Max-Age=" + std::to_string(seconds);
}

bool Access::sessionValid(std::string_view value, Clock::time_point now) const {
    // Every session compared in full, in time that does not depend on where a guess differs.
    std::lock_guard lock(mutex_);
    bool valid = false;
    for (const auto& [v, lapses] : sessions_) valid |= sameToken(v, value) && now < lapses;
    return valid;
}

} // namespace glyphcast::net
