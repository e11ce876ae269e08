#include "server/net/StaticFiles.h"

#include "server/net/HttpText.h"

#include <fstream>
#include <sstream>

namespace glyphcast::net {

Reply staticFile(const std::filesystem::path& webRoot, std::string_view rawPath) {
    std::string path = percentDecode(rawPath);
    if (path.empty() || path.front() != '/' || path.find('\0') != std::string::npos || path.find('\\') != std::string::npos)
        return Reply::error(protocol::ErrorCode::BadRequest, "bad path");
    if (path.back() == '/') path += "index.html";
    std::filesystem::path relative;
    std::string_view rest = std::string_view(path).substr(1);
    while (!rest.empty()) {
        const std::size_t slash = rest.find('/');
        const std::string_view segment = rest.substr(0, slash);
        if (segment.empty() || segment.front() == '.') return Reply::error(protocol::ErrorCode::NotFound, "no such file");
        relative /= std::string(segment);
        if (slash == std::string_view::npos) break;
        rest = rest.substr(slash + 1);
    }
    std::error_code fsError;
    const std::filesystem::path full = std::filesystem::weakly_canonical(webRoot / relative, fsError);
    const std::string root = webRoot.string() + "/";
    if (fsError || full.string().rfind(root, 0) != 0 || !std::filesystem::is_regular_file(full, fsError))
        return Reply::error(protocol::ErrorCode::NotFound, "no such file");
    std::ifstream in(full, std::ios::binary);
    std::ostringstream body;
    body << in.rdbuf();
    Reply r;
    r.contentType = contentType(full);
    r.cacheControl = "no-cache";
    r.headers = {{"X-Content-Type-Options", "nosniff"},
                 {"Content-Security-Policy", "default-src 'self'; img-src 'self' blob: data:; connect-src 'self' ws: wss:"}};
    r.body = body.str();
    r.fileBody = true;
    return r;
}

} // namespace glyphcast::net