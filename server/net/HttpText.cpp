#include "server/net/HttpText.h"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <boost/json.hpp>

#include <cctype>

namespace glyphcast::net {

namespace json = boost::json;

std::string percentDecode(std::string_view s, bool plusIsSpace) {
    std::string out;
    out.reserve(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) && std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
            out.push_back(static_cast<char>(std::stoi(std::string(s.substr(i + 1, 2)), nullptr, 16)));
            i += 2;
        } else out.push_back(plusIsSpace && s[i] == '+' ? ' ' : s[i]);
    }
    return out;
}

std::string_view targetPath(std::string_view target) { return target.substr(0, target.find('?')); }

std::optional<std::string> queryParam(std::string_view target, std::string_view name) {
    const std::size_t q = target.find('?');
    if (q == std::string_view::npos) return std::nullopt;
    std::string_view rest = target.substr(q + 1);
    while (!rest.empty()) {
        const std::size_t amp = rest.find('&');
        const std::string_view pair = rest.substr(0, amp);
        const std::size_t eq = pair.find('=');
        if (pair.substr(0, eq) == name) return eq == std::string_view::npos ? std::string() : percentDecode(pair.substr(eq + 1), true);
        if (amp == std::string_view::npos) break;
        rest = rest.substr(amp + 1);
    }
    return std::nullopt;
}

std::optional<std::string> cookie(std::string_view header, std::string_view name) {
    while (!header.empty()) {
        const std::size_t semi = header.find(';');
        std::string_view pair = header.substr(0, semi);
        while (!pair.empty() && pair.front() == ' ') pair.remove_prefix(1);
        const std::size_t eq = pair.find('=');
        if (eq != std::string_view::npos && pair.substr(0, eq) == name) return std::string(pair.substr(eq + 1));
        if (semi == std::string_view::npos) break;
        header = header.substr(semi + 1);
    }
    return std::nullopt;
}

bool sameToken(std::string_view a, std::string_view b) {
    // Constant time for equal lengths: the comparison leaks no prefix.
    if (a.size() != b.size()) return false;
    unsigned char diff = 0;
    for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
    return diff == 0;
}

std::string hostName(std::string_view hostPort) {
    if (const std::size_t scheme = hostPort.find("://"); scheme != std::string_view::npos) hostPort = hostPort.substr(scheme + 3);
    std::string host;
    if (!hostPort.empty() && hostPort.front() == '[') {
        const std::size_t close = hostPort.find(']');
        host = std::string(hostPort.substr(1, close == std::string_view::npos ? std::string_view::npos : close - 1));
    } else host = std::string(hostPort.substr(0, hostPort.find(':')));
    for (char& c : host) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return host;
}

bool isLoopbackName(const std::string& host) {
    if (host == "localhost") return true;
    in_addr v4{};
    if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;  // 127.0.0.0/8, dotted quads only
    in6_addr v6{};
    return inet_pton(AF_INET6, host.c_str(), &v6) == 1 && IN6_IS_ADDR_LOOPBACK(&v6);
}

std::string localRedirect(std::string_view path) {
    // "//evil.example/" and "/\\evil.example/" are other sites to a browser: one slash only.
    const std::size_t start = path.find_first_not_of("/\\");
    return "/" + std::string(start == std::string_view::npos ? std::string_view() : path.substr(start));
}

std::string contentType(const std::filesystem::path& p) {
    const std::string ext = p.extension().string();
    if (ext == ".html") return "text/html; charset=utf-8";
    if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
    if (ext == ".css") return "text/css; charset=utf-8";
    if (ext == ".svg") return "image/svg+xml";
    if (ext == ".png") return "image/png";
    if (ext == ".ico") return "image/x-icon";
    if (ext == ".json") return "application/json";
    return "application/octet-stream";
}

std::string errorJson(protocol::ErrorCode code, std::string_view message) {
    return json::serialize(json::object{{"error", json::object{{"code", protocol::errorCodeName(code)}, {"message", message}}}});
}

} // namespace glyphcast::net