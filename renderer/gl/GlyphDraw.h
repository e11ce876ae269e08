#pragma once

#include "renderer/ViewParams.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/GlyphList.h"
#include "renderer/gl/ViewUniforms.h"

namespace glyphcast {

// Draws a GlyphList with one indirect instanced draw: either ray cast into the G-buffer
// (stage 4.1) or, as the depth pre-pass (stage 1), depth only. Both use one program, so a
// glyph's pre-pass pixels and depths are its frame pixels and depths, to the last bit. The
// caller binds the framebuffer. Render thread only.
class GlyphDraw {
public:
    GlyphDraw();  // throws GlError

    // depthFunc: GL_GREATER on a cleared buffer, GL_GEQUAL over the pre-pass depth (never
    // nearer than the frame's depth, and level with it where an occluder shows).
    void drawGlyphs(const GlyphList& list, const ViewParams& view, float splatThresholdPx, GLenum depthFunc);
    void drawPrepass(const GlyphList& list, const ViewParams& view, float splatThresholdPx);

private:
    void draw(const GlyphList& list, const ViewParams& view, float splat, bool prepass);
    gl::Program program_;
    ViewUniforms view_;
    GLint prepass_;
    gl::VertexArray vao_;
};

} // namespace glyphcast
