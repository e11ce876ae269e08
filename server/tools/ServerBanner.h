#pragma once

// What glyphcast-server prints for a person to open it. A token the server made (--token auto)
// is printed in the URL, since nobody else knows it; one read from a file (--token @FILE) stays
// out of the output, which lands in journald and in Slurm's output file, and the banner names
// the file instead.

#include <optional>
#include <string>

namespace glyphcast::tools {

inline std::string openBanner(const std::string& host, unsigned port, const std::string& tokenArg, const std::optional<std::string>& token) {
    const std::string url = "http://" + (host.find(':') != std::string::npos ? "[" + host + "]" : host) + ":" + std::to_string(port) + "/";
    if (!token) return "open " + url + " (no access token: --token none)\n";
    if (tokenArg.size() > 1 && tokenArg[0] == '@')
        return "open " + url + "?token=TOKEN, TOKEN being the contents of " + tokenArg.substr(1) + " (keep it private)\n";
    return "open this URL (it holds the access token; keep it private):\n  " + url + "?token=" + *token + "\n";
}

} // namespace glyphcast::tools
