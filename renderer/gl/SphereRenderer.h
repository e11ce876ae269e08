#pragma once

#include "renderer/gl/GlyphPass.h"
#include "renderer/gl/GpuParticles.h"
#include "renderer/gl/RenderTarget.h"

#include <glm/vec4.hpp>

namespace glyphcast {

struct FrameStats {
    std::size_t glyphsSubmitted = 0;
    double gpuMs = 0.0;   // GL timer query around the glyph pass
    double wallMs = 0.0;  // submit to glFinish, on the CPU clock
};

// The baseline frame: every glyph, no culling. Render thread only.
class SphereRenderer {
public:
    SphereRenderer();  // throws GlError

    FrameStats render(const GpuParticles& particles, const ViewParams& view, const GlyphSettings& settings, RenderTarget& target,
                      const glm::vec4& background);

private:
    GlyphPass glyphs_;
    gl::TimerQuery timer_;
};

} // namespace glyphcast
