// libFuzzer target for what the network layer reads from request text before anything else:
// the target's path and query, cookies, Host names, percent escapes, the redirect it builds
// and the access check over all three headers. The input is split at its first two NULs
// into authorization, target and cookie header.
#include "server/net/Access.h"
#include "server/net/HttpText.h"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace glyphcast::net;
    std::string_view text(reinterpret_cast<const char*>(data), size);
    std::string_view parts[3];
    for (int k = 0; k < 2; ++k) {
        const std::size_t nul = text.find('\0');
        parts[k] = text.substr(0, nul);
        text = nul == std::string_view::npos ? std::string_view() : text.substr(nul + 1);
    }
    parts[2] = text;
    (void)percentDecode(parts[1], true);
    const std::string_view path = targetPath(parts[1]);
    const std::string redirect = localRedirect(path);
    if (redirect.empty() || redirect[0] != '/' || (redirect.size() > 1 && (redirect[1] == '/' || redirect[1] == '\\'))) std::abort();  // never off-site
    (void)queryParam(parts[1], "token");
    (void)cookie(parts[2], "glyphcast_token_8080");
    const std::string host = hostName(parts[0]);
    (void)isLoopbackName(host);
    static Access access("fuzz-token-0123456789", {"https://viz.example.org"}, "127.0.0.1");
    (void)access.hostAllowed(parts[0]);
    (void)access.originAllowed(parts[0], parts[2]);
    (void)access.check(parts[0], parts[1], parts[2]);
    return 0;
}
