#include "renderer/gl/FrameRenderer.h"

#include "renderer/gl/Device.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace glyphcast {
namespace {

// The hole fill reads at most this many particles a pixel (owners' blocks beyond are left out:
// any subset of current glyphs fills correctly, only less).
constexpr std::uint64_t kMaxFillParticlesPerPixel = 4;
// Near misses: glyphs the HZB culls that would pass nearer by this many radii (cull.comp). On
// the 1M crack's 1-degree orbit, 1 radius left 61% of cells visible, 2 left 47%, 4 left 39% (the
// still camera's share), 8 the same for twice the glyphs to fill with.
constexpr float kNearMissRadii = 4.0f;
// A second round runs when the first lets more glyphs through than this and than last frame's owners.
constexpr std::size_t kSecondRoundFrom = 16384;
// Candidates, in glyph lists, up to which a frame first tries one culling pass before batches.
constexpr std::uint64_t kOptimisticCandidates = 16;

} // namespace

std::optional<CullingMode> parseCullingMode(std::string_view name) {
    if (name == "none") return CullingMode::None;
    if (name == "cell") return CullingMode::Cell;
    if (name == "vertex") return CullingMode::Vertex;
    if (name == "both") return CullingMode::Both;
    return std::nullopt;
}

std::string_view cullingModeName(CullingMode mode) {
    switch (mode) {
    case CullingMode::None: return "none";
    case CullingMode::Cell: return "cell";
    case CullingMode::Vertex: return "vertex";
    case CullingMode::Both: return "both";
    }
    return "both";
}

std::optional<CellTestMethod> parseCellTestMethod(std::string_view name) {
    if (name == "hzb") return CellTestMethod::Hzb;
    if (name == "queries") return CellTestMethod::OcclusionQueries;
    return std::nullopt;
}

std::string_view cellTestMethodName(CellTestMethod method) { return method == CellTestMethod::Hzb ? "hzb" : "queries"; }

std::optional<HoleFillMode> parseHoleFillMode(std::string_view name) {
    if (name == "runners-up") return HoleFillMode::RunnersUp;
    if (name == "owner-blocks") return HoleFillMode::OwnerBlocks;
    if (name == "off") return HoleFillMode::Off;
    return std::nullopt;
}

std::string_view holeFillModeName(HoleFillMode mode) {
    switch (mode) {
    case HoleFillMode::RunnersUp: return "runners-up";
    case HoleFillMode::OwnerBlocks: return "owner-blocks";
    case HoleFillMode::Off: return "off";
    }
    return "runners-up";
}

std::string_view stageName(Stage stage) {
    static constexpr std::string_view names[] = {"prepass", "queries", "pyramid", "fill", "cell test", "upload", "cull", "glyphs", "shading", "occluders"};
    return names[static_cast<int>(stage)];
}

FrameRenderer::FrameRenderer() : software_(gl::softwareRasterizer()) {
    // Depth 0..1 straight from z/w (no 0.5 bias): with a float buffer and depth = near / w this
    // keeps ~24 bits of relative precision at every distance.
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    for (auto& q : timestamps_) q = gl::TimestampQuery::create();
}

std::vector<std::vector<ParticleRange>> FrameRenderer::splitIntoBatches(const std::vector<ParticleRange>& ranges, std::size_t batchGlyphs) {
    // Batches end on block boundaries (a range's blocks start at its begin): at least one block each.
    const std::uint64_t limit = std::max<std::uint64_t>(batchGlyphs / kBlockParticles, 1) * kBlockParticles;
    std::vector<std::vector<ParticleRange>> batches;
    std::uint64_t room = 0;
    for (const ParticleRange& r : ranges) {
        for (std::uint64_t done = 0; done < r.count;) {
            if (room == 0) {
                batches.emplace_back();
                room = limit;
            }
            const std::uint64_t n = std::min(r.count - done, room);
            const std::uint64_t taken = n == r.count - done ? n : n / kBlockParticles * kBlockParticles;
            if (taken == 0) {  // the rest of this batch is smaller than a block
                room = 0;
                continue;
            }
            batches.back().push_back({r.begin + done, taken, r.firstBlock + done / kBlockParticles});
            done += taken;
            room -= taken;
        }
    }
    return batches;
}

template <class AfterCull>
bool FrameRenderer::drawBatch(Scene& scene, ViewHistory& h, const FrameSettings& s, const std::vector<ParticleRange>& ranges, std::size_t capacity, bool culling,
                              bool vertexCulling, bool hzb, bool fillRunnersUp, FrameStats& stats, AfterCull afterCull) {
    std::uint64_t candidates = 0;
    for (const ParticleRange& r : ranges) candidates += r.count;
    glyphs_.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(capacity, std::max<std::uint64_t>(candidates, 1))));
    glyphs_.reset();
    GlyphCulling::Settings cs;
    if (s.cullChunkParticles) cs.chunkParticles = s.cullChunkParticles;
    cs.testView = culling;
    cs.testHzb = vertexCulling;
    cs.colourByScalar = s.colourByScalar;
    cs.splatThresholdPx = s.splatThresholdPx;
    cs.hzb = hzb ? &pyramid_ : nullptr;
    cs.ownerBits = culling ? h.bits_.bits.id() : 0;
    if (fillRunnersUp) {
        cs.nearMisses = &h.runnersUp_;
        cs.nearMissRadii = kNearMissRadii;
    }
    culling_.run(scene.gpu(), scene.blockBoxes(), ranges, view_, cs, glyphs_);
    afterCull();
    // The count is needed for the computed splats, the second round and the owners (on llvmpipe
    // the culling pass has finished by then).
    GlyphCommand culled = glyphs_.readCommand();
    if (culled.instanceCount > glyphs_.capacity()) return false;
    drawn_ = &glyphs_;
    // With per-glyph culling, what passed is tested again, as a dense list (recull.comp): small
    // glyphs pixel by pixel on their own pixels, which the culling pass's texel test (and its
    // SIMD lanes, which run in step) cannot afford for every candidate. And when more passed
    // than last frame's owners, gaps the hole fill did not close let glyphs behind them through:
    // their own depths fill the gaps first (the second round), and the test drops the rest.
    if (vertexCulling && hzb && culled.instanceCount > 0 && s.exactTest) {
        const bool secondRound = s.holeFill != HoleFillMode::Off && s.secondRound && culled.instanceCount > std::max<std::size_t>(kSecondRoundFrom, h.occluderCount_);
        if (secondRound) {
            holeFill_.run(glyphs_, culled.instanceCount, view_, s.splatThresholdPx, pyramid_);
            stats.secondRound += culled.instanceCount;
            stats.fillParticles += culled.instanceCount;
        }
        reculled_.reserve(culled.instanceCount);
        culling_.recull(glyphs_, culled.instanceCount, view_, s.splatThresholdPx, pyramid_, reculled_, fillRunnersUp ? &h.runnersUp_ : nullptr,
                        kNearMissRadii);
        const GlyphCommand again = reculled_.readCommand();
        culled.instanceCount = again.instanceCount;
        culled.rayCast = again.rayCast;
        culled.splatted = again.splatted;
        culled.culledHzb += again.culledHzb;
        drawn_ = &reculled_;
    }
    const bool mayCompute = s.splats == SplatMode::Compute || s.splats == SplatMode::Points || (s.splats == SplatMode::Auto && software_);
    draw_.drawGlyphs(*drawn_, view_, s.splatThresholdPx, culling ? GL_GEQUAL : GL_GREATER, culling && hzb ? &pyramid_ : nullptr,
                     mayCompute ? splatPath(s, culled.splatted) : SplatPath::Raster, culled.instanceCount, gbuffer_.get());
    drawnCount_ = culled.instanceCount;
    stats.rayCast += culled.rayCast;
    stats.splatted += culled.splatted;
    stats.culledByHzb += culled.culledHzb;
    stats.culledByBlock += culled.culledBlocks;
    stats.culledByView += culled.culledView;
    stats.skippedOwners += culled.skippedOwners;
    h.lastSplats_ += culled.splatted;
    return true;
}

FrameStats FrameRenderer::render(Scene& scene, const Camera& camera, int width, int height, const FrameSettings& s) {
    return render(scene, camera, width, height, s, own_);
}

FrameStats FrameRenderer::render(Scene& scene, const Camera& worldCamera, int width, int height, const FrameSettings& s, ViewHistory& h) {
    // Nothing degenerate reaches the GPU: it would come back as a NaN image.
    if (auto invalid = validateCamera(worldCamera)) throw std::invalid_argument(*invalid);
    // Everything below is in the scene's own frame (world minus its origin), in double until
    // the eye is subtracted: far from (0, 0, 0) positions keep their float precision.
    Camera camera = worldCamera;
    camera.eye -= scene.origin();
    camera.target -= scene.origin();
    if (width < 1 || height < 1) throw std::invalid_argument("frame size must be at least 1 x 1");
    last_ = &h;
    const auto wallStart = std::chrono::steady_clock::now();
    if (!gbuffer_ || gbuffer_->width() != width || gbuffer_->height() != height) gbuffer_ = std::make_unique<GBuffer>(width, height);
    const CellGrid& grid = scene.grid();
    const bool colourByScalar = s.colourByScalar && scene.gpu().hasScalar();
    if (colourByScalar != h.colourByScalar_) h.valid_ = false;  // owners carry their colours
    if (scene.id() != h.sceneId_) {
        h.sceneId_ = scene.id();
        h.valid_ = false;
        h.order_ = CellOrder{};
        h.boxes_.clear();
        for (const GridCell& c : grid.cells()) h.boxes_.push_back(c.bounds);
    }
    ClipRange clip = fitClipRange(camera, scene.bounds());
    if (s.nearPlane > 0) clip.nearPlane = s.nearPlane;
    view_ = makeViewParams(camera, clip, width, height);
    const bool cellCulling = s.culling == CullingMode::Cell || s.culling == CullingMode::Both;
    const bool vertexCulling = s.culling == CullingMode::Vertex || s.culling == CullingMode::Both;
    const bool culling = s.culling != CullingMode::None;

    FrameStats stats;
    stats.cells = grid.cells().size();
    stats.cellsNonEmpty = grid.nonEmptyCells();
    stats.particles = scene.particles().size();

    // Cells front to back; with cell culling, frustum-classified on the CPU.
    h.order_.update(h.boxes_, camera.eye);
    const Frustum frustum = makeFrustum(camera, clip.nearPlane, static_cast<double>(width) / height);
    std::vector<std::uint8_t> draw(grid.cells().size(), 0);
    std::vector<std::uint32_t> tested;
    std::vector<CellTests::RelativeBox> testBoxes;
    for (std::uint32_t c : h.order_.order()) {
        const GridCell& cell = grid.cells()[c];
        if (cell.count == 0) continue;
        if (!cellCulling) {
            draw[c] = 1;
            continue;
        }
        const BoxClass k = classifyBox(frustum, cell.bounds);
        if (k == BoxClass::Outside) continue;
        ++stats.cellsInFrustum;
        if (k == BoxClass::NearOrInside) {
            draw[c] = 1;
        } else {
            tested.push_back(c);
            testBoxes.push_back({glm::vec3(cell.bounds.lo - camera.eye), glm::vec3(cell.bounds.hi - camera.eye)});
        }
    }
    if (!cellCulling) stats.cellsInFrustum = stats.cellsNonEmpty;
    stats.cellsTested = tested.size();

    std::array<std::chrono::steady_clock::time_point, static_cast<int>(Stage::Count)> finished{};
    const auto frameStart = std::chrono::steady_clock::now();
    auto stamp = [&](Stage stage) {
        if (s.syncStages) {
            glFinish();
            finished[static_cast<std::size_t>(stage)] = std::chrono::steady_clock::now();
        }
        glQueryCounter(timestamps_[static_cast<int>(stage)].id(), GL_TIMESTAMP);
    };
    glQueryCounter(timestamps_.back().id(), GL_TIMESTAMP);  // frame start

    const bool fresh = !h.valid_;
    if (fresh) {  // no owners: sized to the scene, every bit clear
        occluderUpdate_.reset(h.bits_, scene.particles().size());
        h.occluders_.reset();
        h.occluderCount_ = 0;
        h.runnersUpCount_ = 0;
        // Without last frame's owners (a scene's first frame), the hole fill takes the nearest
        // cells in view instead of the owners' blocks: any current glyphs are valid occluders.
        h.fill_.clear();
        if (culling && s.holeFill != HoleFillMode::Off) {
            const std::uint64_t budget = std::max<std::uint64_t>(65536, scene.particles().size() / 8);
            std::uint64_t taken = 0;
            for (std::uint32_t c : h.order_.order()) {
                const GridCell& cell = grid.cells()[c];
                if (cell.count == 0 || classifyBox(frustum, cell.bounds) == BoxClass::Outside) continue;
                h.fill_.push_back({cell.begin, cell.count, cell.firstBlock});
                taken += cell.count;
                if (taken >= budget) break;
            }
        }
        h.valid_ = true;
        h.colourByScalar_ = colourByScalar;
    }

    // Stage 1: pre-pass, straight into the G-buffer.
    std::size_t prepassSplats = 0;
    if (culling) {
        gbuffer_->bindForGlyphs(true);
        // The owners' splats are as many as last frame's, about.
        prepassSplats = draw_.drawGlyphs(h.occluders_, view_, s.splatThresholdPx, GL_GREATER, nullptr, splatPath(s, h.lastSplats_), h.occluderCount_,
                                         gbuffer_.get());
        stats.ownersDrawn = h.occluderCount_;
    }
    stamp(Stage::Prepass);
    // Stage 2, first half: queries go out before the HZB is built, which hides their latency.
    const bool queries = cellCulling && s.cellTest == CellTestMethod::OcclusionQueries && !testBoxes.empty();
    if (queries) cellTests_.issueQueries(testBoxes, view_);
    stamp(Stage::Queries);
    // Stage 3: HZB.
    const bool hzb = vertexCulling || (cellCulling && s.cellTest == CellTestMethod::Hzb && !testBoxes.empty());
    if (hzb) pyramid_.build(gbuffer_->depth(), width, height);
    stamp(Stage::Pyramid);
    // The pre-pass's gaps filled with the depths of the glyphs just behind the owners. With the
    // last frame's view the owners cover every pixel they covered: there are none.
    if (culling) holeFill_.resetCounts();
    const bool moved = fresh || !(view_ == h.view_);
    h.view_ = view_;
    if (hzb && moved && !h.fill_.empty()) {
        HoleFill::Settings fs;
        fs.ownerBits = h.bits_.bits.id();
        fs.splatThresholdPx = s.splatThresholdPx;
        if (s.cullChunkParticles) fs.chunkParticles = s.cullChunkParticles;
        holeFill_.run(scene, h.fill_, view_, fs, pyramid_);
        for (const ParticleRange& r : h.fill_) stats.fillParticles += r.count;
    } else if (hzb && moved && h.runnersUpCount_ > 0) {
        holeFill_.run(h.runnersUp_, h.runnersUpCount_, view_, s.splatThresholdPx, pyramid_);
        stats.fillParticles = h.runnersUpCount_;
    }
    stamp(Stage::Fill);
    // Stage 2, second half: results.
    if (cellCulling && !testBoxes.empty()) {
        const std::vector<std::uint8_t> visible =
            queries ? cellTests_.queryResults() : cellTests_.testHzb(testBoxes, view_, pyramid_);
        for (std::size_t i = 0; i < tested.size(); ++i)
            if (visible[i]) draw[tested[i]] = 1;
    }
    stamp(Stage::CellTest);

    std::vector<ParticleRange> ranges;
    for (std::uint32_t c : h.order_.order()) {
        const GridCell& cell = grid.cells()[c];
        if (cell.count == 0) continue;
        if (!draw[c]) {
            stats.culledByCell += cell.count;
            continue;
        }
        ++stats.cellsVisible;
        stats.candidates += cell.count;
        ranges.push_back({cell.begin, cell.count, cell.firstBlock});
    }
    if (!s.caching)
        for (const ParticleRange& r : ranges) scene.gpu().update(scene.particles(), r.begin, r.count);
    stamp(Stage::Upload);

    // Stage 4.1: per-glyph culling, then the glyphs.
    const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    const bool fillRunnersUp = culling && s.holeFill == HoleFillMode::RunnersUp;
    if (fillRunnersUp) {  // the next frame's runners-up: this frame's near misses, then its drawn glyphs that own no pixel
        h.runnersUp_.reserve(pixels);
        h.runnersUp_.reset();
    }
    gbuffer_->bindForGlyphs(!culling);  // over the pre-pass, or cleared
    h.lastSplats_ = 0;
    // Glyph lists hold a frame's pixels (at least kMinBatchGlyphs). With per-glyph culling,
    // what passes is usually far fewer than the candidates: one pass into such a list, and only
    // if it overflows (a first frame, a jump), again in batches of that many candidates, which
    // cannot. Without it every candidate in view passes: batches at once.
    const std::size_t capacity = s.batchGlyphs ? s.batchGlyphs : std::max(pixels, kMinBatchGlyphs);
    std::uint64_t candidates = 0;
    for (const ParticleRange& r : ranges) candidates += r.count;
    std::vector<std::vector<ParticleRange>> batches;
    bool stamped = false;
    auto stampCull = [&] {
        if (!stamped) stamp(Stage::Cull);
        stamped = true;
    };
    if (candidates > capacity && vertexCulling && !fresh && candidates <= kOptimisticCandidates * capacity) {
        if (drawBatch(scene, h, s, ranges, capacity, culling, vertexCulling, hzb, fillRunnersUp, stats, stampCull)) batches.push_back(ranges);
        else if (fillRunnersUp) h.runnersUp_.reset();  // its near misses come again with the batches
    }
    const bool done = !batches.empty();
    if (!done) batches = splitIntoBatches(ranges, capacity);
    // The owners so far (at most one a pixel) replace h.occluders_ after each batch, so the
    // batch's list can be reused; the pre-pass's are the first (in "none" there are none).
    bool folded = culling, overflowed = false;
    auto fold = [&](const GlyphList* list, std::size_t count) {
        const OccluderUpdate::Counts counts = occluderUpdate_.run(h.bits_, *gbuffer_, {{&h.occluders_, folded ? h.occluderCount_ : 0}, {list, count}},
                                                                  h.occluders_, h.occluderCount_, spare_, fillRunnersUp ? &h.runnersUp_ : nullptr, pixels);
        h.occluderCount_ = counts.occluders;
        h.runnersUpCount_ = counts.runnersUp;
        overflowed = overflowed || counts.overflowed;
        folded = true;
    };
    for (std::size_t b = 0; !done && b < batches.size(); ++b) {
        drawBatch(scene, h, s, batches[b], capacity, culling, vertexCulling, hzb, fillRunnersUp, stats, stampCull);
        if (b + 1 < batches.size()) {
            fold(drawn_, drawnCount_);
            // The batches go front to back: the next is tested against what this one drew too.
            if (hzb) pyramid_.merge(gbuffer_->depth());
        }
    }
    if (batches.empty()) {
        drawn_ = &glyphs_;
        drawnCount_ = 0;
    }
    stampCull();
    stats.batches = batches.size();
    stamp(Stage::Glyphs);
    // Stage 4.2.
    shading_.run(*gbuffer_, view_, s.background);
    stamp(Stage::Shading);
    // Next frame's occluders: the owners of the finished frame.
    fold(drawn_, drawnCount_);
    // Owners beyond the list's room (never seen: the lists share no particle, so there is at
    // most one a pixel) would be marked without being drawn next frame: start afresh instead.
    h.valid_ = !overflowed;
    h.colourByScalar_ = colourByScalar;
    // Or the next frame fills with the blocks of this frame's ray-cast owners.
    h.fill_.clear();
    if (culling && s.holeFill == HoleFillMode::OwnerBlocks)
        h.fill_ = holeFill_.ownerBlocks(scene, h.occluders_, h.occluderCount_, view_, s.splatThresholdPx, kMaxFillParticlesPerPixel * pixels);
    stamp(Stage::Occluders);
    stats.occluders = h.occluderCount_;
    if (stats.fillParticles) {
        const HoleFill::Counts filled = holeFill_.counts();
        stats.fillers = filled.fillers;
        stats.filledPixels = filled.filledPixels;
    }

    h.lastSplats_ += prepassSplats;
    GLuint64 previous = 0;
    glGetQueryObjectui64v(timestamps_.back().id(), GL_QUERY_RESULT, &previous);
    const GLuint64 start = previous;
    for (int i = 0; i < static_cast<int>(Stage::Count); ++i) {
        GLuint64 t = 0;
        glGetQueryObjectui64v(timestamps_[static_cast<std::size_t>(i)].id(), GL_QUERY_RESULT, &t);
        stats.gpuMs[static_cast<std::size_t>(i)] = static_cast<double>(t - previous) * 1e-6;
        previous = t;
    }
    stats.gpuTotalMs = static_cast<double>(previous - start) * 1e-6;
    if (s.syncStages) {  // wall time from one finished stage to the next: honest on llvmpipe too
        auto before = frameStart;
        for (std::size_t i = 0; i < finished.size(); ++i) {
            stats.gpuMs[i] = std::chrono::duration<double, std::milli>(finished[i] - before).count();
            before = finished[i];
        }
        stats.gpuTotalMs = std::chrono::duration<double, std::milli>(before - frameStart).count();
    }
    stats.wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wallStart).count();
    return stats;
}

FrameStats FrameRenderer::renderOwners(const FrameSettings& s) {
    const auto wallStart = std::chrono::steady_clock::now();
    FrameStats stats;
    if (!last_ || !gbuffer_) return stats;

    glQueryCounter(timestamps_.back().id(), GL_TIMESTAMP);
    gbuffer_->bindForGlyphs(true);
    draw_.drawGlyphs(last_->occluders_, view_, s.splatThresholdPx, GL_GREATER, nullptr, splatPath(s, last_->lastSplats_), last_->occluderCount_,
                     gbuffer_.get());
    glQueryCounter(timestamps_[static_cast<int>(Stage::Glyphs)].id(), GL_TIMESTAMP);
    shading_.run(*gbuffer_, view_, s.background);
    glQueryCounter(timestamps_[static_cast<int>(Stage::Shading)].id(), GL_TIMESTAMP);
    stats.ownersDrawn = last_->occluderCount_;
    GLuint64 start = 0, glyphs = 0, shaded = 0;
    glGetQueryObjectui64v(timestamps_.back().id(), GL_QUERY_RESULT, &start);
    glGetQueryObjectui64v(timestamps_[static_cast<int>(Stage::Glyphs)].id(), GL_QUERY_RESULT, &glyphs);
    glGetQueryObjectui64v(timestamps_[static_cast<int>(Stage::Shading)].id(), GL_QUERY_RESULT, &shaded);
    stats.gpuMs[static_cast<int>(Stage::Glyphs)] = static_cast<double>(glyphs - start) * 1e-6;
    stats.gpuMs[static_cast<int>(Stage::Shading)] = static_cast<double>(shaded - glyphs) * 1e-6;
    stats.gpuTotalMs = static_cast<double>(shaded - start) * 1e-6;
    stats.wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wallStart).count();
    return stats;
}

Image FrameRenderer::read(bool withDepth) const { return gbuffer_->read(withDepth ? view_.nearPlane : 0.0f); }

std::size_t FrameRenderer::gpuBytes() const {
    std::size_t bytes = glyphs_.gpuBytes() + spare_.gpuBytes() + own_.gpuBytes() + pyramid_.gpuBytes() + draw_.gpuBytes();
    if (gbuffer_) bytes += static_cast<std::size_t>(gbuffer_->width()) * static_cast<std::size_t>(gbuffer_->height()) * (4 + 4 + 4 + 4 + 4);
    return bytes;
}

} // namespace glyphcast
