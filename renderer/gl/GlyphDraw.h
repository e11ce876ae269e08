#pragma once

#include "renderer/view/ViewParams.h"
#include "renderer/gl/DepthPyramid.h"
#include "renderer/gl/GBuffer.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/GlyphList.h"
#include "renderer/gl/ViewUniforms.h"

namespace glyphcast::gl {

// Draws a GlyphList with one indirect instanced draw, ray cast into the G-buffer: last frame's
// owners first (stage 1, the pre-pass, on a cleared buffer), then the frame's other glyphs
// (stage 4.1). One program for both, so a glyph's pixels and depths agree to the last bit.
// The caller binds the G-buffer. Render thread only.
//
// Splats (glyphs under the splat threshold, one pixel each) go through the rasteriser
// (SplatPath::Raster) or, with SplatPath::Compute, through splats.comp and a resolve over their
// pixel rectangle that writes the same pixels, depths and ids (tests/renderer/CullingGLTest
// compares the two): on llvmpipe a one-pixel quad costs about 0.75 us, a computed splat a third
// of that, and the resolve up to a few milliseconds a frame, so a frame of tens of thousands of
// splats or more is faster computed.
// SplatPath::Points draws them as GL_POINTS after the quads (the comparison: VTK's splats
// are triangles); measured, not chosen by Auto.
enum class SplatPath { Raster, Compute, Points };

class GlyphDraw {
public:
    GlyphDraw();  // throws GlError

    // depthFunc: GL_GREATER on a cleared buffer, GL_GEQUAL over the pre-pass depth (never
    // nearer than the frame's depth, and level with it where an occluder shows).
    // With `prepassDepth` (the pyramid of the pre-pass depth now in the depth buffer), fragments
    // behind it are dropped before their ray cast; the image is the same.
    // SplatPath::Compute and ::Points need the list's glyph count (`count`, read back); Compute
    // also the G-buffer, and
    // returns the number of splats it computed (0 for SplatPath::Raster).
    std::size_t drawGlyphs(const GlyphList& list, const view::ViewParams& view, float splatThresholdPx, GLenum depthFunc,
                    const DepthPyramid* prepassDepth = nullptr, SplatPath splats = SplatPath::Raster, std::size_t count = 0,
                    const GBuffer* gbuffer = nullptr);

    std::size_t gpuBytes() const { return splatPixels_ * 8; }

private:
    std::size_t computeSplats(const GlyphList& list, const view::ViewParams& view, float splatThresholdPx, GLenum depthFunc, std::size_t count, const GBuffer& gbuffer);

    gl::Program program_, splatProgram_, resolveProgram_;
    ViewUniforms view_, splatView_;
    GLint earlyTest_, skipSplats_, points_, splatCount_, splatPass_, splatGreater_, resolveGreater_, resolveWidth_;
    gl::VertexArray vao_, emptyVao_;
    gl::Buffer splatDepth_, splatWinner_;  // by pixel, zero between uses
    gl::Buffer found_;                     // splats in the list, counted by pass 0
    std::size_t splatPixels_ = 0;
    std::size_t groupLimit_;
};

} // namespace glyphcast::gl