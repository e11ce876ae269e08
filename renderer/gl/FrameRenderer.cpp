#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/FrameParts.h"
#include "renderer/view/ShadingModel.h"
#include "renderer/data/Elements.h"

#include "renderer/gl/Device.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace glyphcast::gl {

using detail::cellEdges;
using detail::frameBounds;
using detail::shadeSettings;
using detail::typicalRadiusOf;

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
// Frame::draw's marks of a cell.
constexpr std::uint8_t kDraw = 1, kClipped = 2;

} // namespace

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

protocol::RendererKind FrameRenderer::resolve(protocol::RendererKind kind) {
    if (kind != protocol::RendererKind::Auto) return kind;
    return gl::softwareRasterizer() ? protocol::RendererKind::Cpu : protocol::RendererKind::Gl;
}

FrameRenderer::FrameRenderer(protocol::RendererKind engine, unsigned cpuThreads)
    : software_(gl::softwareRasterizer()), engine_(resolve(engine)), caster_(cpuThreads) {
    // Depth 0..1 straight from z/w (no 0.5 bias): with a float buffer and depth = near / w this
    // keeps ~24 bits of relative precision at every distance.
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    for (auto& q : timestamps_) q = gl::TimestampQuery::create();
}

std::vector<std::vector<ParticleRange>> FrameRenderer::splitIntoBatches(const std::vector<ParticleRange>& ranges, std::size_t batchGlyphs) {
    // Batches end on block boundaries (a range's blocks start at its begin): at least one block each.
    const std::uint64_t limit = std::max<std::uint64_t>(batchGlyphs / data::kBlockParticles, 1) * data::kBlockParticles;
    std::vector<std::vector<ParticleRange>> batches;
    std::uint64_t room = 0;
    for (const ParticleRange& r : ranges) {
        for (std::uint64_t done = 0; done < r.count;) {
            if (room == 0) {
                batches.emplace_back();
                room = limit;
            }
            const std::uint64_t n = std::min(r.count - done, room);
            const std::uint64_t taken = n == r.count - done ? n : n / data::kBlockParticles * data::kBlockParticles;
            if (taken == 0) {  // the rest of this batch is smaller than a block
                room = 0;
                continue;
            }
            batches.back().push_back({r.begin + done, taken, r.firstBlock + done / data::kBlockParticles});
            done += taken;
            room -= taken;
        }
    }
    return batches;
}

// One frame's working state, from render() through its stages (render() for the order).
struct FrameRenderer::Frame {
    Frame(Scene& sc, ViewHistory& hist, const FrameSettings& set) : scene(sc), h(hist), s(set) {}
    Scene& scene;
    ViewHistory& h;
    const FrameSettings& s;
    protocol::Camera camera;  // in the scene's own frame
    int width = 0, height = 0;
    std::size_t pixels = 0;
    protocol::ClipRange clip;
    protocol::ClipPlanes clipPlanes;  // FrameSettings::clip in the scene's frame
    ParticleLook look;                // FrameSettings::hiddenTypes and ::look, resolved for the scene
    view::Frustum frustum;
    bool cellCulling = false, vertexCulling = false, culling = false;
    const ScalarColumn* column = nullptr;  // what colours the glyphs (null: their colours)
    bool fresh = false, queries = false, hzb = false, fillRunnersUp = false;
    std::vector<std::uint32_t> carriedSlots;        // another timestep's owners, found in this scene
    std::vector<ParticleRange> carriedBlocks;       // the blocks holding them
    bool carriedFill = false;                        // their pre-pass leaves gaps where atoms moved
    bool folded = false;      // h.occluders_ holds this frame's owners so far (else last frame's)
    bool overflowed = false;  // an owner fold ran out of room
    FrameStats stats;
    std::vector<std::uint8_t> draw;                 // by cell: kDraw (its particles are candidates), kClipped or 0
    std::vector<std::uint32_t> tested;              // cells whose occlusion is tested on the GPU
    std::vector<CellTests::RelativeBox> testBoxes;  // their boxes, relative to the eye
    std::vector<ParticleRange> ranges;              // the candidates, cells front to back
    GlyphCulling::Settings cull;                    // the culling pass's, built once a frame
    std::size_t prepassSplats = 0;
    std::chrono::steady_clock::time_point wallStart, frameStart;
    std::array<std::chrono::steady_clock::time_point, static_cast<int>(Stage::Count)> finished{};
};

void FrameRenderer::stamp(Frame& f, Stage stage) {
    if (f.s.syncStages) {
        glFinish();
        f.finished[static_cast<std::size_t>(stage)] = std::chrono::steady_clock::now();
    }
    glQueryCounter(timestamps_[static_cast<int>(stage)].id(), GL_TIMESTAMP);
}

template <class AfterCull>
bool FrameRenderer::drawBatch(Frame& f, const std::vector<ParticleRange>& ranges, std::size_t capacity, AfterCull afterCull) {
    const FrameSettings& s = f.s;
    ViewHistory& h = f.h;
    FrameStats& stats = f.stats;
    std::uint64_t candidates = 0;
    for (const ParticleRange& r : ranges) candidates += r.count;
    glyphs_.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(capacity, std::max<std::uint64_t>(candidates, 1))));
    glyphs_.reset();
    culling_.run(f.scene.gpu(), f.scene.blockBoxes(), ranges, view_, f.cull, glyphs_);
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
    if (f.vertexCulling && f.hzb && culled.instanceCount > 0 && s.exactTest) {
        const bool secondRound = s.holeFill != HoleFillMode::Off && s.secondRound && culled.instanceCount > std::max<std::size_t>(kSecondRoundFrom, h.occluderCount_);
        if (secondRound) {
            holeFill_.run(glyphs_, culled.instanceCount, view_, s.splatThresholdPx, pyramid_);
            stats.secondRound += culled.instanceCount;
            stats.fillParticles += culled.instanceCount;
        }
        reculled_.reserve(culled.instanceCount);
        culling_.recull(glyphs_, culled.instanceCount, view_, s.splatThresholdPx, pyramid_, reculled_, f.fillRunnersUp ? &h.runnersUp_ : nullptr,
                        kNearMissRadii);
        const GlyphCommand again = reculled_.readCommand();
        culled.instanceCount = again.instanceCount;
        culled.rayCast = again.rayCast;
        culled.splatted = again.splatted;
        culled.culledHzb += again.culledHzb;
        drawn_ = &reculled_;
    }
    const bool mayCompute = s.splats == SplatMode::Compute || s.splats == SplatMode::Points || (s.splats == SplatMode::Auto && software_);
    draw_.drawGlyphs(*drawn_, view_, s.splatThresholdPx, f.culling ? GL_GEQUAL : GL_GREATER, f.culling && f.hzb ? &pyramid_ : nullptr,
                     mayCompute ? splatPath(s, culled.splatted) : SplatPath::Raster, culled.instanceCount, gbuffer_.get());
    drawnCount_ = culled.instanceCount;
    stats.rayCast += culled.rayCast;
    stats.splatted += culled.splatted;
    stats.culledByHzb += culled.culledHzb;
    stats.culledByBlock += culled.culledBlocks;
    stats.culledByView += culled.culledView;
    stats.culledByClip += culled.culledClip;
    stats.skippedOwners += culled.skippedOwners;
    h.lastSplats_ += culled.splatted;
    return true;
}

FrameStats FrameRenderer::render(Scene& scene, const protocol::Camera& camera, int width, int height, const FrameSettings& s) {
    return render(scene, camera, width, height, s, own_);
}

// The frame's stages in order (the class comment and docs/RENDERING.md).
FrameStats FrameRenderer::render(Scene& scene, const protocol::Camera& worldCamera, int width, int height, const FrameSettings& s, ViewHistory& h) {
    if (engine_ == protocol::RendererKind::Cpu) return renderCpu(scene, worldCamera, width, height, s, h);
    if (scene.residency() == Residency::Host) throw std::logic_error("a scene held on the host is drawn by the CPU renderer only");
    hostFrame_ = false;
    Frame f(scene, h, s);
    begin(f, worldCamera, width, height);
    classifyCells(f);
    f.frameStart = std::chrono::steady_clock::now();
    glQueryCounter(timestamps_.back().id(), GL_TIMESTAMP);  // frame start
    seedIfFresh(f);
    prepass(f);
    testCells(f);
    collectCandidates(f);
    cullAndDraw(f);
    shadeAndKeepOwners(f);
    readTimings(f);
    return f.stats;
}

// The camera in the scene's frame, the frame buffers, the view's history checked against the
// scene and colouring, the view parameters and the modes.
void FrameRenderer::begin(Frame& f, const protocol::Camera& worldCamera, int width, int height) {
    // Nothing degenerate reaches the GPU: it would come back as a NaN image.
    if (auto invalid = protocol::validateCamera(worldCamera)) throw std::invalid_argument(*invalid);
    // Everything below is in the scene's own frame (world minus its origin), in double until
    // the eye is subtracted: far from (0, 0, 0) positions keep their float precision.
    f.camera = worldCamera;
    f.camera.eye -= f.scene.origin();
    f.camera.target -= f.scene.origin();
    if (width < 1 || height < 1) throw std::invalid_argument("frame size must be at least 1 x 1");
    f.width = width;
    f.height = height;
    f.pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    ViewHistory& h = f.h;
    last_ = &h;
    f.wallStart = std::chrono::steady_clock::now();
    if (!gbuffer_ || gbuffer_->width() != width || gbuffer_->height() != height) gbuffer_ = std::make_unique<GBuffer>(width, height);
    gbuffer_->setNormals(f.s.ambientOcclusion);
    lastAoRadius_ = !f.s.ambientOcclusion ? 0.0f : f.s.aoRadius > 0.0f ? f.s.aoRadius : view::shading::kAoReachRadii * typicalRadiusOf(f.scene);
    const data::CellGrid& grid = f.scene.grid();
    if (f.s.hiddenTypes != h.hiddenTypes_ || !(f.s.look == h.look_)) {  // owners of a type hidden now must go; a type shown again may own pixels
        h.valid_ = false;
        h.hiddenTypes_ = f.s.hiddenTypes;
        h.look_ = f.s.look;
    }
    resolveLook(f);
    f.column = columnOf(f.scene, f.s);
    const std::uint64_t colouring = f.column ? f.column->id() : 0;
    if (f.scene.id() == h.sceneId_ && h.valid_ && colouring != h.colouring_) {
        // Another column (or none): last frame's owners and runners-up take its words in place.
        culling_.recolour(f.scene.gpu(), f.column, f.look.typeTable, h.occluders_, h.occluderCount_);
        culling_.recolour(f.scene.gpu(), f.column, f.look.typeTable, h.runnersUp_, h.runnersUpCount_);
        h.colouring_ = colouring;
    }
    if (f.scene.id() != h.sceneId_) {
        // Another timestep of the same trajectory: what owned pixels there seeds the culling here
        // (the culling pass resolves the carried owners again, in this frame's colouring).
        const bool carry = f.s.carryOwners && h.valid_ && h.keys_ && h.keys_->indexed() && f.scene.keys() && f.scene.keys()->indexed() &&
                           f.s.culling != protocol::CullingMode::None && f.s.holeFill != HoleFillMode::Off;
        if (carry) findCarried(f);
        h.keys_ = f.scene.keys();
        h.sceneId_ = f.scene.id();
        h.valid_ = false;
        h.order_ = view::CellOrder{};
        h.boxes_.clear();
        for (const data::GridCell& c : grid.cells()) h.boxes_.push_back(c.bounds);
    }
    f.clip = protocol::fitClipRange(f.camera, frameBounds(f.scene).inflated(f.look.boxGrow));
    if (f.s.nearPlane > 0) f.clip.nearPlane = f.s.nearPlane;
    view_ = view::makeViewParams(f.camera, f.clip, width, height);
    f.clipPlanes = protocol::shifted(protocol::clipPlanes(f.s.clip), f.scene.origin());
    view::setClip(view_, f.clipPlanes, f.camera);
    if (!f.carriedSlots.empty()) adoptCarried(f);
    f.cellCulling = f.s.culling == protocol::CullingMode::Cell || f.s.culling == protocol::CullingMode::Both;
    f.vertexCulling = f.s.culling == protocol::CullingMode::Vertex || f.s.culling == protocol::CullingMode::Both;
    f.culling = f.s.culling != protocol::CullingMode::None;
    f.fillRunnersUp = f.culling && f.s.holeFill == HoleFillMode::RunnersUp;
    f.stats.cells = grid.cells().size();
    f.stats.cellsNonEmpty = grid.nonEmptyCells();
    f.stats.particles = f.scene.particles().size();
}

// The frame's ParticleLook: its hidden types and, restyled, a type table of its own (uploaded
// when it differs from the last one) and how far boxes grow: each sphere's radius may exceed
// the one its cell's and block's boxes were fitted to by at most the largest growth of a type's
// radius, or (own radii) the largest radius times the scale less one.
void FrameRenderer::resolveLook(Frame& f) {
    f.look = ParticleLook{};
    f.look.hiddenTypes = f.s.hiddenTypes;
    const protocol::TypeLook& look = f.s.look;
    if (look.plain()) return;
    const std::vector<data::ParticleType>& before = f.scene.particles().types;
    const std::vector<data::ParticleType> after = data::restyledTypes(before, look);
    std::array<glm::vec4, 256> table{};
    float grow = 0.0f;
    for (std::size_t t = 0; t < after.size() && t < table.size(); ++t) {
        table[t] = glm::vec4(glm::vec3(after[t].colour) / 255.0f, after[t].radius);
        grow = std::max(grow, after[t].radius - before[t].radius);
    }
    if (!f.scene.particles().radii.empty()) grow = std::max(grow, static_cast<float>((look.radiusScale - 1.0) * f.scene.maxRadius()));
    if (!typeTable_.id() || table != uploadedTable_) {
        if (!typeTable_.id()) typeTable_ = gl::makeBuffer(table.data(), sizeof table, GL_DYNAMIC_STORAGE_BIT);
        else glNamedBufferSubData(typeTable_.id(), 0, sizeof table, table.data());
        uploadedTable_ = table;
    }
    f.look.typeTable = typeTable_.id();
    f.look.radiusScale = static_cast<float>(look.radiusScale);
    // A hair more than the growth: the boxes are floats.
    f.look.boxGrow = grow > 0.0f ? grow * 1.0001f + 1e-6f * f.scene.maxRadius() : 0.0f;
}

// Cells front to back; with cell culling, frustum-classified on the CPU: inside or crossing the
// near plane drawn, in the frustum tested on the GPU (testCells), outside culled.
void FrameRenderer::classifyCells(Frame& f) {
    const data::CellGrid& grid = f.scene.grid();
    f.h.order_.update(f.h.boxes_, f.camera.eye);
    f.frustum = view::makeFrustum(f.camera, f.clip.nearPlane, static_cast<double>(f.width) / f.height);
    f.draw.assign(grid.cells().size(), 0);
    for (std::uint32_t c : f.h.order_.order()) {
        const data::GridCell& cell = grid.cells()[c];
        if (cell.count == 0) continue;
        const protocol::Box3 bounds = f.look.boxGrow > 0 ? cell.bounds.inflated(f.look.boxGrow) : cell.bounds;
        if (protocol::outside(f.clipPlanes, bounds)) {  // in every mode: the clip is no culling
            f.draw[c] = kClipped;
            ++f.stats.cellsClipped;
            continue;
        }
        if (!f.cellCulling) {
            f.draw[c] = kDraw;
            continue;
        }
        const view::BoxClass k = view::classifyBox(f.frustum, bounds);
        if (k == view::BoxClass::Outside) continue;
        ++f.stats.cellsInFrustum;
        if (k == view::BoxClass::NearOrInside) {
            f.draw[c] = kDraw;
        } else {
            f.tested.push_back(c);
            f.testBoxes.push_back({glm::vec3(bounds.lo - f.camera.eye), glm::vec3(bounds.hi - f.camera.eye)});
        }
    }
    if (!f.cellCulling) f.stats.cellsInFrustum = f.stats.cellsNonEmpty - f.stats.cellsClipped;
    f.stats.cellsTested = f.tested.size();
}

// A view without owners (its first frame, or the scene or colouring changed): the owner bits
// sized to the scene and clear, and the hole fill given the nearest cells in view instead.
void FrameRenderer::seedIfFresh(Frame& f) {
    ViewHistory& h = f.h;
    f.fresh = !h.valid_;
    if (!f.fresh) return;
    occluderUpdate_.reset(h.bits_, f.scene.particles().size());
    h.occluders_.reset();
    h.occluderCount_ = 0;
    h.runnersUpCount_ = 0;
    // Without last frame's owners (a scene's first frame), the hole fill takes the nearest
    // cells in view instead of the owners' blocks: any current glyphs are valid occluders.
    h.fill_.clear();
    if (f.culling && f.s.holeFill != HoleFillMode::Off) {
        const data::CellGrid& grid = f.scene.grid();
        const std::uint64_t budget = std::max<std::uint64_t>(65536, f.scene.particles().size() / 8);
        std::uint64_t taken = 0;
        for (std::uint32_t c : h.order_.order()) {
            const data::GridCell& cell = grid.cells()[c];
            const protocol::Box3 bounds = cell.bounds.inflated(f.look.boxGrow);
            if (cell.count == 0 || view::classifyBox(f.frustum, bounds) == view::BoxClass::Outside || protocol::outside(f.clipPlanes, bounds)) continue;
            h.fill_.push_back({cell.begin, cell.count, cell.firstBlock});
            taken += cell.count;
            if (taken >= budget) break;
        }
    }
    h.valid_ = true;
    h.colouring_ = f.column ? f.column->id() : 0;
}

// Last frame's owners, of another timestep's scene, found in this one by their keys: their new
// indices (f.carriedSlots) and the blocks that hold them (f.carriedBlocks).
void FrameRenderer::findCarried(Frame& f) {
    ViewHistory& h = f.h;
    const data::SceneKeys& before = *h.keys_;
    const data::SceneKeys& now = *f.scene.keys();
    const std::vector<std::uint32_t> indices = h.occluders_.readIndices(h.occluderCount_);
    // The cells holding particles, in particle order, to find a particle's block.
    std::vector<const data::GridCell*> cells;
    for (const data::GridCell& c : f.scene.grid().cells())
        if (c.count) cells.push_back(&c);
    std::vector<std::pair<std::uint64_t, std::uint32_t>> found;  // (block, slot)
    found.reserve(indices.size());
    for (std::uint32_t i : indices) {
        if (i >= before.keyOf.size()) continue;
        const std::uint32_t slot = now.slot(before.keyOf[i]);
        if (slot == data::SceneKeys::kNoSlot) continue;  // gone in this timestep
        const auto cell = std::upper_bound(cells.begin(), cells.end(), slot, [](std::uint64_t s, const data::GridCell* c) { return s < c->begin; });
        if (cell == cells.begin()) continue;
        const data::GridCell& c = **(cell - 1);
        found.emplace_back(c.firstBlock + (slot - c.begin) / data::kBlockParticles, slot);
    }
    std::sort(found.begin(), found.end());
    found.erase(std::unique(found.begin(), found.end()), found.end());
    f.carriedSlots.clear();
    f.carriedBlocks.clear();
    for (const auto& [block, slot] : found) {
        f.carriedSlots.push_back(slot);
        if (!f.carriedBlocks.empty() && f.carriedBlocks.back().firstBlock == block) continue;
        const auto cell = std::upper_bound(cells.begin(), cells.end(), block, [](std::uint64_t b, const data::GridCell* c) { return b < c->firstBlock; });
        const data::GridCell& c = **(cell - 1);
        const std::uint64_t first = c.begin + (block - c.firstBlock) * data::kBlockParticles;
        f.carriedBlocks.push_back({first, std::min<std::uint64_t>(data::kBlockParticles, c.begin + c.count - first), block});
    }
}

// The carried owners become this view's owners in the new scene: the bitset marks them, and
// the culling pass, walking only their blocks and keeping only them, resolves them into the
// occluder list (their new positions, radii and colours), which the pre-pass draws.
void FrameRenderer::adoptCarried(Frame& f) {
    ViewHistory& h = f.h;
    const std::uint64_t n = f.scene.particles().size();
    std::vector<std::uint32_t> bits(std::max<std::uint64_t>((n + 31) / 32, 1), 0u);
    for (std::uint32_t slot : f.carriedSlots) bits[slot >> 5] |= 1u << (slot & 31u);
    h.bits_.bits = gl::makeBuffer(bits.data(), static_cast<GLsizeiptr>(bits.size() * sizeof(std::uint32_t)));  // as OccluderUpdate::reset sizes it
    h.bits_.particles = n;
    h.occluders_.reserve(f.carriedSlots.size());
    h.occluders_.reset();
    GlyphCulling::Settings cs;
    cs.testView = false;  // every one, in view or not: the list and the bitset stay equal
    cs.column = f.column;
    cs.look = f.look;
    cs.splatThresholdPx = f.s.splatThresholdPx;
    cs.ownerBits = h.bits_.bits.id();
    cs.ownersOnly = true;
    if (f.s.cullChunkParticles) cs.chunkParticles = f.s.cullChunkParticles;
    culling_.run(f.scene.gpu(), f.scene.blockBoxes(), f.carriedBlocks, view_, cs, h.occluders_);
    h.occluderCount_ = std::min<std::size_t>(h.occluders_.readCommand().instanceCount, h.occluders_.capacity());
    h.runnersUpCount_ = 0;
    // Where atoms moved, the owners at their new places leave gaps: the fill takes their blocks
    // (the glyphs beside and behind them), as HoleFillMode::OwnerBlocks does after a camera move.
    h.fill_.clear();
    h.fill_ = f.carriedBlocks;
    f.carriedFill = true;
    h.valid_ = true;
    h.colouring_ = f.column ? f.column->id() : 0;
    f.stats.carriedOwners = h.occluderCount_;
}

// Stage 1: last frame's owners, straight into the G-buffer.
void FrameRenderer::prepass(Frame& f) {
    if (f.culling) {
        gbuffer_->bindForGlyphs(true);
        // The owners' splats are as many as last frame's, about.
        f.prepassSplats = draw_.drawGlyphs(f.h.occluders_, view_, f.s.splatThresholdPx, GL_GREATER, nullptr, splatPath(f.s, f.h.lastSplats_),
                                           f.h.occluderCount_, gbuffer_.get());
        f.stats.ownersDrawn = f.h.occluderCount_;
    }
    stamp(f, Stage::Prepass);
}

// Stages 2 and 3: the cell tests' queries, the HZB, the hole fill, the cell tests' results.
void FrameRenderer::testCells(Frame& f) {
    const FrameSettings& s = f.s;
    ViewHistory& h = f.h;
    // Stage 2, first half: queries go out before the HZB is built, which hides their latency.
    f.queries = f.cellCulling && s.cellTest == protocol::CellTestMethod::OcclusionQueries && !f.testBoxes.empty();
    if (f.queries) cellTests_.issueQueries(f.testBoxes, view_);
    stamp(f, Stage::Queries);
    // Stage 3: HZB.
    f.hzb = f.vertexCulling || (f.cellCulling && s.cellTest == protocol::CellTestMethod::Hzb && !f.testBoxes.empty());
    // Other ranks' occluders, into the pre-pass depth (every rank, every culled frame).
    if (s.occluders && f.culling) s.occluders->exchange(*gbuffer_);
    if (f.hzb) pyramid_.build(gbuffer_->depth(), f.width, f.height);
    stamp(f, Stage::Pyramid);
    // The pre-pass's gaps filled with the depths of the glyphs just behind the owners. With the
    // last frame's view the owners cover every pixel they covered: there are none.
    if (f.culling) holeFill_.resetCounts();
    const bool moved = f.fresh || f.carriedFill || !(view_ == h.view_);
    h.view_ = view_;
    if (f.hzb && moved && !h.fill_.empty()) {
        HoleFill::Settings fs;
        fs.ownerBits = h.bits_.bits.id();
        fs.look = f.look;
        fs.splatThresholdPx = s.splatThresholdPx;
        if (s.cullChunkParticles) fs.chunkParticles = s.cullChunkParticles;
        holeFill_.run(f.scene, h.fill_, view_, fs, pyramid_);
        for (const ParticleRange& r : h.fill_) f.stats.fillParticles += r.count;
    } else if (f.hzb && moved && h.runnersUpCount_ > 0) {
        holeFill_.run(h.runnersUp_, h.runnersUpCount_, view_, s.splatThresholdPx, pyramid_);
        f.stats.fillParticles = h.runnersUpCount_;
    }
    stamp(f, Stage::Fill);
    // Stage 2, second half: results.
    if (f.cellCulling && !f.testBoxes.empty()) {
        const std::vector<std::uint8_t> visible = f.queries ? cellTests_.queryResults() : cellTests_.testHzb(f.testBoxes, view_, pyramid_);
        for (std::size_t i = 0; i < f.tested.size(); ++i)
            if (visible[i]) f.draw[f.tested[i]] = kDraw;
    }
    stamp(f, Stage::CellTest);
}

// The visible cells' particles, front to back (uploaded again without caching), and the
// culling pass's settings for the frame.
void FrameRenderer::collectCandidates(Frame& f) {
    const data::CellGrid& grid = f.scene.grid();
    for (std::uint32_t c : f.h.order_.order()) {
        const data::GridCell& cell = grid.cells()[c];
        if (cell.count == 0) continue;
        if (f.draw[c] == kClipped) {
            f.stats.culledByClip += cell.count;
            continue;
        }
        if (f.draw[c] != kDraw) {
            f.stats.culledByCell += cell.count;
            continue;
        }
        ++f.stats.cellsVisible;
        f.stats.candidates += cell.count;
        f.ranges.push_back({cell.begin, cell.count, cell.firstBlock});
    }
    if (!f.s.caching)
        for (const ParticleRange& r : f.ranges) f.scene.gpu().update(f.scene.particles(), r.begin, r.count);
    stamp(f, Stage::Upload);

    GlyphCulling::Settings& cs = f.cull;
    if (f.s.cullChunkParticles) cs.chunkParticles = f.s.cullChunkParticles;
    cs.testView = f.culling;
    cs.testHzb = f.vertexCulling;
    cs.column = f.column;
    cs.look = f.look;
    cs.splatThresholdPx = f.s.splatThresholdPx;
    cs.hzb = f.hzb ? &pyramid_ : nullptr;
    cs.ownerBits = f.culling ? f.h.bits_.bits.id() : 0;
    if (f.fillRunnersUp) {
        cs.nearMisses = &f.h.runnersUp_;
        cs.nearMissRadii = kNearMissRadii;
    }
}

// The owners so far (at most one a pixel: the lists share no particle) replace h.occluders_,
// from it (the pre-pass's, or the batches' before; in "none" at first nothing) and the first
// `count` of `list`.
void FrameRenderer::foldOwners(Frame& f, const GlyphList* list, std::size_t count) {
    ViewHistory& h = f.h;
    const OccluderUpdate::Counts counts = occluderUpdate_.run(h.bits_, *gbuffer_, {{&h.occluders_, f.folded ? h.occluderCount_ : 0}, {list, count}},
                                                              h.occluders_, h.occluderCount_, spare_, f.fillRunnersUp ? &h.runnersUp_ : nullptr, f.pixels);
    h.occluderCount_ = counts.occluders;
    h.runnersUpCount_ = counts.runnersUp;
    f.overflowed = f.overflowed || counts.overflowed;
    f.folded = true;
}

// Stage 4.1: per-glyph culling and the glyphs. Glyph lists hold a frame's pixels (at least
// kMinBatchGlyphs). With per-glyph culling, what passes is usually far fewer than the
// candidates: one pass into such a list, and only if it overflows (a first frame, a jump),
// again in batches of that many candidates, which cannot. Without it every candidate in view
// passes: batches at once. Leaves the last batch's list in drawn_ / drawnCount_.
void FrameRenderer::cullAndDraw(Frame& f) {
    if (f.fillRunnersUp) {  // the next frame's runners-up: this frame's near misses, then its drawn glyphs that own no pixel
        f.h.runnersUp_.reserve(f.pixels);
        f.h.runnersUp_.reset();
    }
    gbuffer_->bindForGlyphs(!f.culling);  // over the pre-pass, or cleared
    f.h.lastSplats_ = 0;
    const std::size_t capacity = f.s.batchGlyphs ? f.s.batchGlyphs : std::max(f.pixels, kMinBatchGlyphs);
    std::uint64_t candidates = 0;
    for (const ParticleRange& r : f.ranges) candidates += r.count;
    std::vector<std::vector<ParticleRange>> batches;
    bool stamped = false;
    auto stampCull = [&] {
        if (!stamped) stamp(f, Stage::Cull);
        stamped = true;
    };
    if (candidates > capacity && f.vertexCulling && !f.fresh && candidates <= kOptimisticCandidates * capacity) {
        if (drawBatch(f, f.ranges, capacity, stampCull)) batches.push_back(f.ranges);
        else if (f.fillRunnersUp) f.h.runnersUp_.reset();  // its near misses come again with the batches
    }
    const bool done = !batches.empty();
    if (!done) batches = splitIntoBatches(f.ranges, capacity);
    // The owners so far replace h.occluders_ after each batch, so the batch's list can be reused.
    f.folded = f.culling;
    for (std::size_t b = 0; !done && b < batches.size(); ++b) {
        drawBatch(f, batches[b], capacity, stampCull);
        if (b + 1 < batches.size()) {
            foldOwners(f, drawn_, drawnCount_);
            // The batches go front to back: the next is tested against what this one drew too.
            if (f.hzb) pyramid_.merge(gbuffer_->depth());
        }
    }
    if (batches.empty()) {
        drawn_ = &glyphs_;
        drawnCount_ = 0;
    }
    stampCull();
    f.stats.batches = batches.size();
    stamp(f, Stage::Glyphs);
}

// Stage 4.2, then the next frame's occluders: the owners of the finished frame.
void FrameRenderer::shadeAndKeepOwners(Frame& f) {
    ViewHistory& h = f.h;
    lastOutline_ = f.s.cellOutline ? cellEdges(f.scene, f.camera) : std::vector<glm::vec3>{};
    shading_.run(*gbuffer_, view_, shadeSettings(f.s, f.column, lastAoRadius_, lastOutline_));
    stamp(f, Stage::Shading);
    foldOwners(f, drawn_, drawnCount_);
    // Owners beyond the list's room (never seen: the lists share no particle, so there is at
    // most one a pixel) would be marked without being drawn next frame: start afresh instead.
    h.valid_ = !f.overflowed;
    h.colouring_ = f.column ? f.column->id() : 0;
    lastColumn_ = f.column;
    // Or the next frame fills with the blocks of this frame's ray-cast owners.
    h.fill_.clear();
    if (f.culling && f.s.holeFill == HoleFillMode::OwnerBlocks)
        h.fill_ = holeFill_.ownerBlocks(f.scene, h.occluders_, h.occluderCount_, view_, f.s.splatThresholdPx, kMaxFillParticlesPerPixel * f.pixels);
    stamp(f, Stage::Occluders);
    f.stats.occluders = h.occluderCount_;
    if (f.stats.fillParticles) {
        const HoleFill::Counts filled = holeFill_.counts();
        f.stats.fillers = filled.fillers;
        f.stats.filledPixels = filled.filledPixels;
    }
    h.lastSplats_ += f.prepassSplats;
}

// The stages' GPU times from the timestamp queries (or, with syncStages, the wall time from
// one finished stage to the next) and the frame's wall time.
void FrameRenderer::readTimings(Frame& f) {
    FrameStats& stats = f.stats;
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
    if (f.s.syncStages) {  // wall time from one finished stage to the next: honest on llvmpipe too
        auto before = f.frameStart;
        for (std::size_t i = 0; i < f.finished.size(); ++i) {
            stats.gpuMs[i] = std::chrono::duration<double, std::milli>(f.finished[i] - before).count();
            before = f.finished[i];
        }
        stats.gpuTotalMs = std::chrono::duration<double, std::milli>(before - f.frameStart).count();
    }
    stats.wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - f.wallStart).count();
}

const ScalarColumn* FrameRenderer::columnOf(const Scene& scene, const FrameSettings& s) {
    if (s.column && s.column->count() == scene.particles().size()) return s.column;
    return s.colourByScalar ? scene.ownColumn() : nullptr;
}

void FrameRenderer::shadeAgain(const FrameSettings& s) {
    target();  // a host-shaded CPU frame's layers go up first
    if (gbuffer_) shading_.run(*gbuffer_, view_, shadeSettings(s, lastColumn_, lastAoRadius_, lastOutline_));
}

FrameStats FrameRenderer::renderOwners(const FrameSettings& s) {
    const auto wallStart = std::chrono::steady_clock::now();
    FrameStats stats;
    if (!last_ || !gbuffer_) return stats;
    hostFrame_ = false;

    glQueryCounter(timestamps_.back().id(), GL_TIMESTAMP);
    gbuffer_->bindForGlyphs(true);
    draw_.drawGlyphs(last_->occluders_, view_, s.splatThresholdPx, GL_GREATER, nullptr, splatPath(s, last_->lastSplats_), last_->occluderCount_,
                     gbuffer_.get());
    glQueryCounter(timestamps_[static_cast<int>(Stage::Glyphs)].id(), GL_TIMESTAMP);
    shading_.run(*gbuffer_, view_, shadeSettings(s, last_->colouring_ ? lastColumn_ : nullptr, lastAoRadius_, lastOutline_));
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

view::Image FrameRenderer::read(bool withDepth) const {
    if (hostFrame_) return readHostFrame(withDepth);
    return gbuffer_->read(withDepth ? view_.nearPlane : 0.0f);
}

std::vector<std::uint32_t> FrameRenderer::readIds() const { return hostFrame_ ? hostIds() : gbuffer_->readIds(); }

std::uint32_t FrameRenderer::idAt(int x, int y) const {
    if (hostFrame_) return hostIdAt(x, y);
    return gbuffer_ ? gbuffer_->idAt(x, y) : 0;
}

std::size_t FrameRenderer::gpuBytes() const {
    std::size_t bytes = glyphs_.gpuBytes() + spare_.gpuBytes() + own_.gpuBytes() + pyramid_.gpuBytes() + draw_.gpuBytes();
    if (gbuffer_) bytes += static_cast<std::size_t>(gbuffer_->width()) * static_cast<std::size_t>(gbuffer_->height()) * (4 + 4 + 4 + 4 + 4);
    return bytes;
}

} // namespace glyphcast::gl