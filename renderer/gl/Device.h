#pragma once

#include <epoxy/gl.h>

#include <string>

namespace glyphcast::gl {

// Whether the current context renders on the CPU (Mesa llvmpipe or softpipe, SwiftShader). Some
// passes choose their shape by it: on llvmpipe a compute workgroup costs about 4.5 us before it
// works and a one-pixel quad about 0.75 us, where a GPU pays next to nothing for either.
inline bool softwareRasterizer() {
    const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const std::string name = renderer ? renderer : "";
    return name.find("llvmpipe") != std::string::npos || name.find("softpipe") != std::string::npos || name.find("SwiftShader") != std::string::npos;
}

// Workgroups for a pass whose workgroups loop over their work: a few dozen on a CPU rasteriser
// (enough for every thread), one a work item up to the dispatch limit on a GPU.
inline std::size_t loopingGroupLimit(bool software) { return software ? 64 : 65535; }

} // namespace glyphcast::gl