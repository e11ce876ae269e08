#include "renderer/dist/RankRenderer.h"

#include "renderer/view/ShadingModel.h"

#include <chrono>

namespace glyphcast::dist {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

} // namespace

RankRenderer::RankRenderer(MPI_Comm comm, const WholeSet& whole) : comm_(comm), whole_(whole), compositor_(comm) { MPI_Comm_rank(comm_, &rank_); }

gl::FrameSettings RankRenderer::wholeSettings(gl::FrameSettings s) const {
    s.sceneBounds = whole_.sphereBounds;
    if (s.ambientOcclusion && !(s.aoRadius > 0.0f)) s.aoRadius = view::shading::kAoReachRadii * whole_.typicalRadius;
    if (!s.colourRange && whole_.columnRange) s.colourRange = whole_.columnRange;
    // Picked glyphs are named by their global id, which no rank's shading knows yet.
    s.highlight = {};
    return s;
}

RankRenderer::Frame RankRenderer::render(gl::Scene& scene, const protocol::Camera& camera, int width, int height, const gl::FrameSettings& settings) {
    Frame f;
    const auto start = Clock::now();
    const gl::FrameSettings s = wholeSettings(settings);
    f.local = renderer_.render(scene, camera, width, height, s);
    auto t0 = Clock::now();
    gl::GBufferLayers layers = renderer_.target()->readLayers(s.ambientOcclusion);
    f.readMs = msSince(t0);
    f.composite = compositor_.composite(layers, rank_ == 0 ? &globalIds_ : nullptr);
    if (rank_ == 0) {
        t0 = Clock::now();
        renderer_.target()->writeLayers(layers);
        renderer_.shadeAgain(s, gl::FrameRenderer::columnOf(scene, s) != nullptr);
        glFinish();
        f.shadeMs = msSince(t0);
        width_ = width;
        height_ = height;
    }
    f.totalMs = msSince(start);
    return f;
}

std::uint64_t RankRenderer::globalIdAt(int x, int y) const {
    if (x < 0 || y < 0 || x >= width_ || y >= height_ || globalIds_.empty()) return 0;
    return globalIds_[static_cast<std::size_t>(height_ - 1 - y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)];
}

} // namespace glyphcast::dist
