#pragma once

// The web client's files: a request path resolved under the web root, or refused. No "..",
// no hidden files, no symlink out of the root. No Beast.

#include "server/net/Reply.h"

#include <filesystem>
#include <string_view>

namespace glyphcast::net {

// `webRoot` canonical; `rawPath` the request target's path, still percent-encoded.
Reply staticFile(const std::filesystem::path& webRoot, std::string_view rawPath);

} // namespace glyphcast::net