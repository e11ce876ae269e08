#pragma once

#include "renderer/ViewParams.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/GlyphList.h"
#include "renderer/gl/ViewUniforms.h"

namespace glyphcast {

// Draws a GlyphList with one indirect instanced draw: either ray cast into the G-buffer
// (stage 4.1) or, as the depth pre-pass (stage 1), each glyph's exact silhouette at its
// farthest depth. Both use one program, so a pixel a glyph covers in the pre-pass is a pixel
// it covers in the frame, to the last bit. The caller binds the framebuffer. Render thread only.
class GlyphDraw {
public:
    GlyphDraw();  // throws GlError

    // depthFunc: GL_GREATER on a cleared buffer, GL_GEQUAL over the pre-pass depth (its
    // far-depth silhouettes are never nearer than the glyphs' exact depth, but can be level).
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
