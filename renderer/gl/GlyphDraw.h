#pragma once

#include "renderer/ViewParams.h"
#include "renderer/gl/DepthPyramid.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/GlyphList.h"
#include "renderer/gl/ViewUniforms.h"

namespace glyphcast {

// Draws a GlyphList with one indirect instanced draw, ray cast into the G-buffer: last frame's
// owners first (stage 1, the pre-pass, on a cleared buffer), then the frame's other glyphs
// (stage 4.1). One program for both, so a glyph's pixels and depths agree to the last bit.
// The caller binds the framebuffer. Render thread only.
class GlyphDraw {
public:
    GlyphDraw();  // throws GlError

    // depthFunc: GL_GREATER on a cleared buffer, GL_GEQUAL over the pre-pass depth (never
    // nearer than the frame's depth, and level with it where an occluder shows).
    // With `prepassDepth` (the pyramid of the pre-pass depth now in the depth buffer), fragments
    // behind it are dropped before their ray cast; the image is the same.
    void drawGlyphs(const GlyphList& list, const ViewParams& view, float splatThresholdPx, GLenum depthFunc,
                    const DepthPyramid* prepassDepth = nullptr);

private:
    gl::Program program_;
    ViewUniforms view_;
    GLint earlyTest_;
    gl::VertexArray vao_;
};

} // namespace glyphcast
