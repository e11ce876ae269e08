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

std::array<std::uint64_t, 2> RankRenderer::gatherHighlights(const gl::Scene* scene, const std::vector<std::uint32_t>& keys) const {
    std::array<std::uint64_t, 2> glyphs{};
    if (keys.empty()) return glyphs;  // the same on every rank: none calls the gather
    // This rank's glyph of each key: a particle's key is unique in the whole timestep, so at
    // most one rank finds it.
    std::array<std::uint32_t, 2> mine{};
    if (scene)
        for (std::size_t k = 0; k < keys.size() && k < mine.size(); ++k) {
            const auto& sceneKeys = scene->keys();
            const std::uint32_t index = sceneKeys ? sceneKeys->find(keys[k]) : (keys[k] < scene->particles().size() ? keys[k] : data::SceneKeys::kNoSlot);
            mine[k] = index == data::SceneKeys::kNoSlot ? 0 : index + 1;
        }
    int size = 1;
    MPI_Comm_size(comm_, &size);
    std::vector<std::uint32_t> all(rank_ == 0 ? 2 * static_cast<std::size_t>(size) : 0);
    MPI_Gather(mine.data(), 2, MPI_UINT32_T, all.data(), 2, MPI_UINT32_T, 0, comm_);
    for (int r = 0; r < size && rank_ == 0; ++r)
        for (std::size_t k = 0; k < 2; ++k)
            if (const std::uint32_t g = all[2 * static_cast<std::size_t>(r) + k]; g && !glyphs[k]) glyphs[k] = (static_cast<std::uint64_t>(r) << 32) | g;
    return glyphs;
}

void RankRenderer::markHighlights(gl::GBufferLayers& layers, const std::array<std::uint64_t, 2>& glyphs, gl::FrameSettings& settings) const {
    // Marks no glyph id reaches (an id is an index + 1 of one rank's part).
    constexpr std::array<std::uint32_t, 2> kMarks{0xffffffffu, 0xfffffffeu};
    settings.highlight = {};
    for (std::size_t k = 0; k < 2; ++k)
        if (glyphs[k]) settings.highlight[k] = kMarks[k];
    if (!glyphs[0] && !glyphs[1]) return;
    for (std::size_t p = 0; p < layers.ids.size() && p < globalIds_.size(); ++p)
        for (std::size_t k = 0; k < 2; ++k)
            if (glyphs[k] && globalIds_[p] == glyphs[k]) layers.ids[p] = kMarks[k];
}

RankRenderer::Frame RankRenderer::render(gl::FrameRenderer& renderer, gl::Scene& scene, const protocol::Camera& camera, int width, int height,
                                         const gl::FrameSettings& settings, gl::ViewHistory* history, const std::vector<std::uint32_t>& highlightKeys) {
    Frame f;
    const auto start = Clock::now();
    gl::FrameSettings s = settings;
    s.highlight = {};  // each rank's glyph ids are its part's: the highlight is marked after the composite
    s.occluders = share_.get();
    f.local = history ? renderer.render(scene, camera, width, height, s, *history) : renderer.render(scene, camera, width, height, s);
    if (share_) f.shareMs = share_->lastMs();
    auto t0 = Clock::now();
    gl::GBufferLayers layers = renderer.target()->readLayers(s.ambientOcclusion);
    f.readMs = msSince(t0);
    f.composite = compositor_.composite(layers, rank_ == 0 ? &globalIds_ : nullptr);
    const std::array<std::uint64_t, 2> highlighted = gatherHighlights(&scene, highlightKeys);
    if (rank_ == 0) {
        t0 = Clock::now();
        markHighlights(layers, highlighted, s);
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

RankRenderer::Frame RankRenderer::renderNothing(int width, int height, bool normals, const std::vector<std::uint32_t>& highlightKeys) {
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
    gatherHighlights(nullptr, highlightKeys);
    f.totalMs = msSince(start);
    return f;
}

std::uint64_t RankRenderer::globalIdAt(int x, int y) const {
    if (x < 0 || y < 0 || x >= width_ || y >= height_ || globalIds_.empty()) return 0;
    return globalIds_[static_cast<std::size_t>(height_ - 1 - y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)];
}

} // namespace glyphcast::dist
