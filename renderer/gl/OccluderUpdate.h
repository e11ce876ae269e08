#pragma once

#include "renderer/gl/GBuffer.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/GlyphList.h"

#include <cstddef>

namespace glyphcast {

// After a frame: the glyphs of its list that own at least one pixel (from the G-buffer ids)
// become the occluders of the next frame's depth pre-pass. Any set of current glyphs, drawn at
// their exact depth, is a valid occluder set (the frame's depth at a pixel is never farther
// than any sphere's there); these are the smallest that cover everything visible. Render thread only.
class OccluderUpdate {
public:
    OccluderUpdate();  // throws GlError

    // `drawn` is the number of glyphs in `frame` (its command's instanceCount).
    void run(const GBuffer& gbuffer, const GlyphList& frame, std::size_t drawn, GlyphList& occluders);

private:
    gl::Program owners_, compact_;
    GLint count_, first_;
    gl::Buffer flags_;
    std::size_t flagCapacity_ = 0;
};

} // namespace glyphcast
