#include "renderer/dist/RankRenderer.h"

#include "renderer/view/ShadingModel.h"

#include <chrono>

namespace glyphcast::dist {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

} // namespace

RankRenderer::RankRenderer(MPI_Comm comm, bool shareOccluders) : comm_(comm), compositor_(comm) {
    MPI_Comm_rank(comm_, &rank_);
    if (shareOccluders) share_ = std::make_unique<OccluderShare>(comm_);
}

RankRenderer::Frame RankRenderer::render(gl::FrameRenderer& renderer, gl::Scene& scene, const protocol::Camera& camera, int width, int height,
                                         const gl::FrameSettings& settings, gl::ViewHistory* history) {
    Frame f;
    const auto start = Clock::now();
    gl::FrameSettings s = settings;
    s.highlight = {};  // picked glyphs are named by their global id, which no rank's shading knows yet
    s.occluders = share_.get();
    f.local = history ? renderer.render(scene, camera, width, height, s, *history) : renderer.render(scene, camera, width, height, s);
    if (share_) f.shareMs = share_->lastMs();
    auto t0 = Clock::now();
    gl::GBufferLayers layers = renderer.target()->readLayers(s.ambientOcclusion);
    f.readMs = msSince(t0);
    f.composite = compositor_.composite(layers, rank_ == 0 ? &globalIds_ : nullptr);
    if (rank_ == 0) {
        t0 = Clock::now();
        renderer.target()->writeLayers(layers);
        renderer.shadeAgain(s);
        glFinish();
        f.shadeMs = msSince(t0);
        width_ = width;
        height_ = height;
    }
    f.totalMs = msSince(start);
    return f;
}

RankRenderer::Frame RankRenderer::renderNothing(int width, int height, bool normals) {
    Frame f;
    const auto start = Clock::now();
    gl::GBufferLayers layers;
    layers.width = width;
    layers.height = height;
    const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    layers.words.assign(pixels, 0);
    layers.nDotV.assign(pixels, 0);
    layers.ids.assign(pixels, 0);
    layers.depth.assign(pixels, 0.0f);
    if (normals) layers.normals.assign(pixels, 0);
    f.composite = compositor_.composite(layers, nullptr);
    f.totalMs = msSince(start);
    return f;
}

std::uint64_t RankRenderer::globalIdAt(int x, int y) const {
    if (x < 0 || y < 0 || x >= width_ || y >= height_ || globalIds_.empty()) return 0;
    return globalIds_[static_cast<std::size_t>(height_ - 1 - y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)];
}

} // namespace glyphcast::dist
