#pragma once

// The server URL the client tools take (glyphcast-loadtest, glyphcast-soak): ws://HOST:PORT[/PATH]
// [?token=T], or the http:// URL glyphcast-server prints (then the path is /ws).

#include <optional>
#include <string>

namespace glyphcast::tools {

struct WsUrl {
    std::string host, port, target, token;
};

// The URL's parts, or nullopt with `error` set.
inline std::optional<WsUrl> parseWsUrl(const std::string& url, std::string& error) {
    std::string rest;
    for (const char* scheme : {"ws://", "http://"})
        if (url.rfind(scheme, 0) == 0) rest = url.substr(std::string(scheme).size());
    if (rest.empty()) {
        error = "--url must start with ws:// or http:// (wss:// is not supported: use the SSH tunnel)";
        return std::nullopt;
    }
    WsUrl u;
    const std::size_t slash = rest.find_first_of("/?");
    const std::string hostPort = rest.substr(0, slash);
    const std::string pathQuery = slash == std::string::npos ? "" : rest.substr(slash);
    const std::size_t colon = hostPort.rfind(':');
    u.host = hostPort.substr(0, colon);
    u.port = colon == std::string::npos ? "80" : hostPort.substr(colon + 1);
    if (u.host.empty()) {
        error = "--url has no host";
        return std::nullopt;
    }
    const std::size_t q = pathQuery.find('?');
    const std::string path = pathQuery.substr(0, q);
    if (q != std::string::npos) {
        const std::string query = pathQuery.substr(q + 1);
        const std::size_t t = query.find("token=");
        if (t != std::string::npos && (t == 0 || query[t - 1] == '&')) u.token = query.substr(t + 6, query.find('&', t) - t - 6);
    }
    u.target = path.empty() || path == "/" ? "/ws" : path;
    return u;
}

} // namespace glyphcast::tools
