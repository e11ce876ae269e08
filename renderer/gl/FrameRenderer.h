#pragma once

#include "protocol/Camera.h"
#include "protocol/Clip.h"
#include "protocol/TypeLook.h"
#include "protocol/RenderOptions.h"
#include "renderer/cpu/RayCaster.h"
#include "renderer/view/CellCulling.h"
#include "renderer/view/Image.h"
#include "renderer/gl/CellTests.h"
#include "renderer/gl/DeferredShading.h"
#include "renderer/gl/DepthPyramid.h"
#include "renderer/gl/GBuffer.h"
#include "renderer/gl/GlyphCulling.h"
#include "renderer/gl/GlyphDraw.h"
#include "renderer/gl/GlyphList.h"
#include "renderer/gl/HoleFill.h"
#include "renderer/gl/OccluderUpdate.h"
#include "renderer/gl/Scene.h"
#include "renderer/view/ColourMaps.h"
#include "renderer/view/ShadingModel.h"

#include <array>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

namespace glyphcast::gl {

// Culling modes and cell tests are the protocol's (protocol/RenderOptions.h).
// How splats reach the G-buffer (GlyphDraw): Auto computes them on a CPU rasteriser when a pass
// is expected to draw at least kComputeSplatsFrom of them (the glyph pass: the culling pass's
// count; the pre-pass: the view's last frame), and rasterises them elsewhere; the image is the same.
enum class SplatMode { Auto, Raster, Compute, Points };
inline constexpr std::size_t kComputeSplatsFrom = 16384;
inline constexpr std::size_t kMinBatchGlyphs = std::size_t{1} << 20;

// What the hole fill (HoleFill) fills the pre-pass's gaps with after a camera move: last frame's
// runners-up (its near misses and the glyphs it drew that own no pixel), the blocks of its
// owners, or nothing (the culling of the paper). Speed only: the image is the same.
enum class HoleFillMode { RunnersUp, OwnerBlocks, Off };
std::optional<HoleFillMode> parseHoleFillMode(std::string_view name);
std::string_view holeFillModeName(HoleFillMode mode);

// Occluders of other processes drawing other parts of the same frame (MPI ranks, renderer/dist):
// the culling then also skips what their glyphs hide. Called on every rank at the same point of
// every culled frame (a collective).
class OccluderExchange {
public:
    virtual ~OccluderExchange() = default;
    // After the pre-pass (last frame's owners at their exact depth), before the pyramid: where
    // the others' occluders lie nearer, `target` takes their depth with no glyph (id 0, so the
    // composite takes the pixel from the rank that drew it), and a pre-pass glyph of this rank
    // behind them leaves the pixel, so it is no owner next frame. The pyramid, the depth test
    // and every culling test then see the others' occluders too.
    virtual void exchange(GBuffer& target) = 0;
};

struct FrameSettings {
    protocol::CullingMode culling = protocol::CullingMode::Both;
    protocol::CellTestMethod cellTest = protocol::CellTestMethod::Hzb;
    bool caching = true;              // false: the visible cells' particles are uploaded every frame
    float splatThresholdPx = view::shading::kDefaultSplatThresholdPx;
    // What colours the glyphs: `column` (a column of the scene's particles, in its order), else
    // with colourByScalar the scene's own column (Scene::ownColumn) when it has one, else the
    // particles' own or type colours. A column shows through `colourMap` over `colourRange`
    // (nullopt: the column's own range). The map and range are applied in shading; a change of
    // column recolours last frame's owners in place: the culling keeps them either way.
    const ScalarColumn* column = nullptr;
    bool colourByScalar = true;
    view::ColourMap colourMap = view::ColourMap::Viridis;
    std::optional<glm::vec2> colourRange;
    glm::vec3 background{0.08f, 0.09f, 0.11f};
    double nearPlane = 0.0;           // 0: fitted to the scene's bounds
    // Waits for each stage to finish before the next starts. llvmpipe runs the rasteriser
    // behind the command stream, so its timestamps credit a stage's work to later ones; this
    // makes the per-stage times honest at the cost of the overlap (diagnostics only).
    bool syncStages = false;
    SplatMode splats = SplatMode::Auto;
    // Particles a culling dispatch binds at most (0: GlyphCulling::kChunkParticles, 8M). Tests
    // set it small to run the many-chunk path of big sets on small data.
    std::uint64_t cullChunkParticles = 0;
    // Candidates culled and drawn in one batch, so the glyph lists are sized by this, not by
    // the data (0: the frame's pixels, at least kMinBatchGlyphs). Tests set it small.
    std::size_t batchGlyphs = 0;
    HoleFillMode holeFill = HoleFillMode::RunnersUp;
    // A second culling round when the first lets many glyphs through (FrameRenderer.cpp): those
    // glyphs fill the HZB and are tested again. Needs vertex culling and a hole fill.
    bool secondRound = true;
    // What the culling pass let through is tested again pixel by pixel (small glyphs) before it
    // is drawn, and the second round runs there; off: the culling pass's test only.
    bool exactTest = true;
    // A new timestep of a keyed trajectory starts from last timestep's pixel owners (found by
    // key); off: from first-frame seeding, as a new data set does (benchmarks compare the two).
    bool carryOwners = true;
    // Picked particles shown tinted and outlined: their indices in the scene + 1 (0: none).
    // Shading only: which glyphs are drawn, and where, is the same.
    std::array<std::uint32_t, 2> highlight{};
    // Types not drawn, a bit a type index (bit t of word t / 32): their particles are neither
    // glyphs nor occluders, so what they hid shows. A change starts the view's culling afresh.
    std::array<std::uint32_t, 8> hiddenTypes{};
    // The view's clip, in world coordinates: what lies outside is not drawn, and cells and blocks
    // wholly outside are skipped before any test (docs/RENDERING.md "Clip").
    protocol::Clip clip;
    // How the types are drawn: every radius scaled, element types at covalent radii, per-type
    // colours and radii by name (data::restyledTypes). Boxes grow to hold spheres grown past
    // the radii they were fitted to, so the culling stays exact; a change starts the view's
    // culling afresh.
    protocol::TypeLook look;
    // Ambient occlusion in shading (docs/RENDERING.md "Ambient occlusion"): screen-space, from
    // the G-buffer's depth and normals, within aoRadius world units (0: kAoReachRadii typical
    // radii of the scene). Shading only: what is culled and drawn is the same.
    bool ambientOcclusion = false;
    float aoRadius = 0.0f;
    // The simulation cell's edges (the file's cell, else the spheres' bounds) drawn over the
    // frame where no sphere lies in front of them. Shading only.
    bool cellOutline = false;
    // On MPI ranks: the others' occluders, exchanged before the tests (null: this one's alone).
    // Speed only: the composited image is the same.
    OccluderExchange* occluders = nullptr;
};

enum class Stage : int { Prepass, Queries, Pyramid, Fill, CellTest, Upload, Cull, Glyphs, Shading, Occluders, Count };
std::string_view stageName(Stage stage);

struct FrameStats {
    std::size_t cells = 0, cellsNonEmpty = 0, cellsInFrustum = 0, cellsTested = 0, cellsVisible = 0;
    std::uint64_t particles = 0;
    std::uint64_t candidates = 0;   // particles of visible cells, read by the culling pass
    std::uint64_t culledByCell = 0; // particles of non-empty cells culled (frustum or occlusion)
    std::uint64_t culledByView = 0; // glyphs behind the near plane or off screen
    std::uint64_t culledByHzb = 0;
    std::uint64_t culledByBlock = 0;  // of culledByHzb, in blocks whose box was hidden
    // Particles the clip removed: of cells or blocks wholly outside it (never read), and glyphs
    // one by one. cellsClipped: the non-empty cells wholly outside.
    std::uint64_t culledByClip = 0;
    std::size_t cellsClipped = 0;
    std::uint64_t ownersDrawn = 0;    // last frame's pixel owners, drawn first (the pre-pass)
    std::uint64_t skippedOwners = 0;  // candidates skipped by the culling pass as drawn already
    std::uint64_t rayCast = 0, splatted = 0;  // the frame's other glyphs
    std::uint64_t occluders = 0;    // glyphs owning pixels: the next frame's pre-pass
    // The hole fill (HoleFill): particles it read (last frame's owner blocks, or on a first
    // frame the nearest cells), of those the glyphs that filled pixels, and the pixels filled.
    std::uint64_t fillParticles = 0, fillers = 0, filledPixels = 0;
    std::uint64_t secondRound = 0;  // glyphs the second culling round tested again (0: none ran)
    // A new scene of the same trajectory (another timestep): last frame's owners found in it by
    // their keys, drawn as this frame's pre-pass (0: a cold start).
    std::uint64_t carriedOwners = 0;
    std::size_t batches = 0;        // of at most FrameSettings::batchGlyphs candidates each
    // The CPU renderer's (RendererKind::Cpu): tiles of 8 x 8 rays cast, the tree's nodes and
    // leaves they entered, and the spheres they tested (no culling stages: the fields above but
    // the cells and particles stay 0).
    std::uint64_t tiles = 0, treeNodes = 0, treeLeaves = 0, spheresTested = 0;
    std::array<double, static_cast<int>(Stage::Count)> gpuMs{};
    double gpuTotalMs = 0.0;
    double wallMs = 0.0;
    std::uint64_t glyphsDrawn() const { return ownersDrawn + rayCast + splatted; }
    double cellsVisiblePercent() const { return cellsNonEmpty ? 100.0 * static_cast<double>(cellsVisible) / static_cast<double>(cellsNonEmpty) : 0.0; }
};

// What one viewer's frames carry from one to the next: last frame's pixel owners (as a glyph
// list and a bitset) and the cell order. A FrameRenderer renders any number of views with one
// set of frame buffers, so a server keeps one of these per session (a bit a particle and 24 B
// an owner) rather than a renderer (frame-sized buffers) per session. Render thread only.
class ViewHistory {
public:
    std::size_t gpuBytes() const { return occluders_.gpuBytes() + bits_.gpuBytes() + runnersUp_.gpuBytes(); }

private:
    friend class FrameRenderer;
    GlyphList occluders_;
    OwnerBits bits_;
    std::size_t occluderCount_ = 0;
    bool valid_ = false;
    std::uint64_t colouring_ = 0;  // the column the glyph lists' words were resolved with (its id; 0: colours)
    std::array<std::uint32_t, 8> hiddenTypes_{};  // the types its owners were found without
    protocol::TypeLook look_;                     // and the look they were drawn with
    std::size_t lastSplats_ = 0;   // splats the last frame drew (those of its pre-pass when computed)
    std::vector<ParticleRange> fill_;  // a first frame's hole fill: the nearest cells
    GlyphList runnersUp_;              // the next frame's hole fill: near misses and glyphs drawn that own no pixel
    std::size_t runnersUpCount_ = 0;
    view::ViewParams view_;                  // of the last frame: the same view again leaves no gaps to fill
    std::uint64_t sceneId_ = 0;
    std::shared_ptr<const data::SceneKeys> keys_;  // the keys of the scene the owners belong to
    std::vector<protocol::Box3> boxes_;
    view::CellOrder order_;
};

// The culled frame of Grottel et al. (docs/RENDERING.md), stage by stage:
// 1 pre-pass of last frame's pixel-owning glyphs at their exact depth, into the full G-buffer
// (they are part of the frame; the culling pass skips them); 2 cell tests
// (frustum on the CPU, then HZB compute or occlusion queries); 3 HZB; 4.1 per-glyph culling
// with the nearest depth (compute) and the ray-cast glyph pass into a G-buffer; 4.2 deferred
// shading. Every mode, "none" included, goes through the same glyph and shading passes, so the
// modes differ only in which hidden glyphs are skipped. Render thread only.
class FrameRenderer {
public:
    // `engine`: the GL path, or the CPU ray caster (docs/RENDERING.md, "The CPU renderer") on
    // `cpuThreads` threads (0: the machine's), whose G-buffer goes through the same shading, so
    // ambient occlusion, the outline, colour maps, picks and highlights are the GL path's; Auto
    // picks by the EGL device (resolve). Throws GlError.
    explicit FrameRenderer(protocol::RendererKind engine = protocol::RendererKind::Gl, unsigned cpuThreads = 0);
    // Auto resolved: cpu on a software rasteriser (Mesa llvmpipe), gl on a GPU; others as they are.
    static protocol::RendererKind resolve(protocol::RendererKind kind);
    protocol::RendererKind engine() const { return engine_; }  // Gl or Cpu
    unsigned cpuThreads() const { return caster_.threads(); }
    void setCpuThreads(unsigned threads) { caster_.setThreads(threads); }

    FrameStats render(Scene& scene, const protocol::Camera& camera, int width, int height, const FrameSettings& settings);
    // The same for one of several views sharing this renderer's buffers: `history` is that
    // view's, read and updated. The image is the same either way. Both throw
    // std::invalid_argument for a camera validateCamera refuses, or an empty size.
    FrameStats render(Scene& scene, const protocol::Camera& camera, int width, int height, const FrameSettings& settings, ViewHistory& history);

    // The colouring a frame of `scene` with `settings` shows: the column (null: the particles'
    // colours), and the range its map spans.
    static const ScalarColumn* columnOf(const Scene& scene, const FrameSettings& settings);
    static glm::vec2 colourRangeOf(const ScalarColumn& column, const FrameSettings& settings) { return settings.colourRange.value_or(column.range()); }

    // The oracle: a frame of exactly the glyphs that owned a pixel in the last frame (its
    // occluder list), drawn and shaded without any culling work, with the last frame's camera.
    // After an exact ("none") frame it is the lower bound every culling mode approaches.
    FrameStats renderOwners(const FrameSettings& settings);

    // Shades the G-buffer again with the last frame's view, column (its words are that column's
    // values, or colours without one) and `settings`, after its layers were replaced (a
    // composite of several ranks' G-buffers, renderer/dist; a part's column has the whole
    // set's range).
    void shadeAgain(const FrameSettings& settings);
    // The G-buffer (a CPU frame shaded on the host has its layers uploaded first; its shaded
    // colour is then stale until shadeAgain).
    GBuffer* target();

    // The last frame: shaded colour (and view distance), glyph ids, the drawn glyph list.
    view::Image read(bool withDepth = false) const;
    std::vector<std::uint32_t> readIds() const;
    // The last frame's glyph id (particle index + 1; 0: background) at pixel (x, y), from the
    // top left: what a pick reads.
    std::uint32_t idAt(int x, int y) const;
    const GlyphList& glyphs() const { return glyphs_; }
    // Whether the last frame's picture shows a splat (a glyph narrower than the splat threshold
    // drawn as one flat pixel): then it is not the reference's. Reads back 4 bytes.
    bool splatsShown() const { return !hostFrame_ && shading_.splatsShown(); }
    const GlyphList& occluders() const { return (last_ ? *last_ : own_).occluders_; }
    const view::ViewParams& view() const { return view_; }
    const DepthPyramid& pyramid() const { return pyramid_; }  // of the last frame that built one

    // Forgets last frame's occluders (as after a data change): the next frame seeds its pre-pass
    // with the nearest cells' glyphs. Of render()'s own history.
    void invalidate() { own_.valid_ = false; }
    std::size_t occluderCount() const { return (last_ ? *last_ : own_).occluderCount_; }

    // Call before destroying a history this renderer may have rendered last.
    void forget(const ViewHistory& history) {
        if (last_ == &history) last_ = nullptr;
    }

    std::size_t gpuBytes() const;  // frame buffers: G-buffer, HZB, glyph lists, and its own history

private:
    // Ranges cut into batches of at most `batchGlyphs` particles, on block boundaries.
    static std::vector<std::vector<ParticleRange>> splitIntoBatches(const std::vector<ParticleRange>& ranges, std::size_t batchGlyphs);
    // The stages of render(), in order, on one frame's state (FrameRenderer.cpp).
    struct Frame;
    void begin(Frame& f, const protocol::Camera& worldCamera, int width, int height);
    void classifyCells(Frame& f);
    void resolveLook(Frame& f);
    void seedIfFresh(Frame& f);
    // Last frame's owners of another timestep's scene found in f.scene by their keys, then made
    // this frame's pre-pass (FrameRenderer.cpp).
    void findCarried(Frame& f);
    void adoptCarried(Frame& f);
    void prepass(Frame& f);
    void testCells(Frame& f);
    void collectCandidates(Frame& f);
    void cullAndDraw(Frame& f);
    void shadeAndKeepOwners(Frame& f);
    void readTimings(Frame& f);
    // The CPU engine's frame (FrameRendererCpu.cpp): the tree ray cast into the G-buffer's
    // layers on the host and shaded there, or, with ambient occlusion or the outline, uploaded
    // and shaded by the GL path's passes.
    FrameStats renderCpu(Scene& scene, const protocol::Camera& worldCamera, int width, int height, const FrameSettings& s, ViewHistory& h);
    // read(), readIds() and idAt() of a frame shaded on the host (hostFrame_).
    view::Image readHostFrame(bool withDepth) const;
    std::vector<std::uint32_t> hostIds() const;
    std::uint32_t hostIdAt(int x, int y) const;
    void stamp(Frame& f, Stage stage);  // the end of a stage: timestamp (and with syncStages, its wall time)
    void foldOwners(Frame& f, const GlyphList* list, std::size_t count);
    // Culls one batch into a list of `capacity` glyphs (with the second round when it lets many
    // through) and draws it; leaves what it drew in drawn_ / drawnCount_ and adds its counts to
    // the frame's stats. Returns false, drawing nothing, when more than `capacity` passed.
    // `culled` runs after the culling pass (the frame's timestamp).
    template <class AfterCull>
    bool drawBatch(Frame& f, const std::vector<ParticleRange>& ranges, std::size_t capacity, AfterCull culled);
    // `splats`: how many the pass is expected to draw.
    SplatPath splatPath(const FrameSettings& s, std::size_t splats) const {
        if (s.splats == SplatMode::Auto) return software_ && splats >= kComputeSplatsFrom ? SplatPath::Compute : SplatPath::Raster;
        if (s.splats == SplatMode::Points) return SplatPath::Points;
        return s.splats == SplatMode::Compute ? SplatPath::Compute : SplatPath::Raster;
    }

    bool software_;
    protocol::RendererKind engine_;
    cpu::RayCaster caster_;
    view::GBufferLayers layers_;  // the CPU engine's G-buffer on the host, kept from frame to frame
    // The last frame was the CPU engine's, shaded on the host (no ambient occlusion or outline):
    // hostImage_ and layers_ are the frame; the GL G-buffer holds nothing of it.
    bool hostFrame_ = false;
    view::Image hostImage_;
    GlyphDraw draw_;
    GlyphCulling culling_;
    CellTests cellTests_;
    DepthPyramid pyramid_;
    DeferredShading shading_;
    OccluderUpdate occluderUpdate_;
    HoleFill holeFill_;
    std::unique_ptr<GBuffer> gbuffer_;
    float lastAoRadius_ = 0.0f;  // the last frame's reach (0: no occlusion), for renderOwners
    std::vector<glm::vec3> lastOutline_;  // the last frame's cell edges (relative to its eye)
    gl::Buffer typeTable_;        // a restyled frame's types (ParticleLook::typeTable)
    std::array<glm::vec4, 256> uploadedTable_{};
    GlyphList glyphs_, spare_, reculled_;
    const GlyphList* drawn_ = nullptr;  // the last batch's drawn list (glyphs_ or reculled_) and count
    std::size_t drawnCount_ = 0;
    ViewHistory own_;                   // render() without a history
    ViewHistory* last_ = nullptr;       // the history of the last frame (renderOwners)
    const ScalarColumn* lastColumn_ = nullptr;  // the column the last frame showed (renderOwners)
    view::ViewParams view_;
    std::array<gl::TimestampQuery, static_cast<int>(Stage::Count) + 1> timestamps_;
};

} // namespace glyphcast::gl