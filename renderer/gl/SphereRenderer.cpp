#include "renderer/gl/SphereRenderer.h"

#include <algorithm>
#include <chrono>

namespace glyphcast {

SphereRenderer::SphereRenderer() : timer_(gl::TimerQuery::create()) {
    // Depth 0..1 straight from z/w (no 0.5 bias): with a float buffer and depth = near / w this
    // keeps ~24 bits of relative precision at every distance.
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
}

FrameStats SphereRenderer::render(const GpuParticles& particles, const ViewParams& view, const GlyphSettings& settings,
                                  RenderTarget& target, const glm::vec4& background) {
    const auto start = std::chrono::steady_clock::now();
    target.bindAndClear(background);
    glBeginQuery(GL_TIME_ELAPSED, timer_.id());
    // Instance counts are GLsizei: draw in chunks so 10^9-scale sets stay in range.
    constexpr std::size_t kChunk = std::size_t{1} << 30;
    for (std::size_t first = 0; first < particles.count(); first += kChunk)
        glyphs_.draw(particles, view, settings, first, std::min(kChunk, particles.count() - first));
    glEndQuery(GL_TIME_ELAPSED);
    GLuint64 ns = 0;
    glGetQueryObjectui64v(timer_.id(), GL_QUERY_RESULT, &ns);
    glFinish();
    FrameStats stats;
    stats.glyphsSubmitted = particles.count();
    stats.gpuMs = static_cast<double>(ns) * 1e-6;
    stats.wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return stats;
}

} // namespace glyphcast
