#pragma once

#include "renderer/ViewParams.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/GpuParticles.h"

namespace glyphcast {

struct GlyphSettings {
    float splatThresholdPx = 1.0f;
    bool colourByScalar = false;
};

// Draws every glyph of a GpuParticles as a ray-cast sphere (or a one-pixel splat when it
// projects smaller than the threshold) into the bound framebuffer, with exact depth.
// Render thread only.
class GlyphPass {
public:
    GlyphPass();  // compiles its program; throws GlError

    // Draws instances [first, first + count) of `particles`.
    void draw(const GpuParticles& particles, const ViewParams& view, const GlyphSettings& settings, std::size_t first, std::size_t count);

private:
    gl::Program program_;
    gl::VertexArray vao_;
    GLint uEyeHigh_, uEyeLow_, uViewRotation_, uProjScale_, uViewport_, uNear_, uSplat_, uColourByScalar_, uScalarRange_;
};

} // namespace glyphcast
