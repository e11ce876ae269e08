// Culling must never change the picture: every mode against "none", frame after frame along
// camera paths (so last frame's occluders carry over, camera jumps included), on dense and
// sparse data, from outside, at the edge of and inside the data.

#include "renderer/data/PreparedFrame.h"
#include "renderer/data/Synthetic.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <random>

namespace glyphcast {
namespace {

constexpr int kWidth = 256, kHeight = 192;

struct FrameDiff {
    std::uint64_t ties = 0;    // differing pixels where both images hold the same depth
    std::uint64_t errors = 0;  // differing pixels at different depths: a culling bug
    double worstGap = 0.0;     // largest relative depth gap of an error
};

// A pixel may differ only where two glyphs meet at the same depth (the draw order decides
// which one shows there, and the order depends on what was culled).
FrameDiff compareFrames(const view::Image& expected, const view::Image& actual) {
    FrameDiff d;
    for (std::size_t i = 0; i < expected.viewDepth.size(); ++i) {
        const bool same = std::equal(expected.rgba.begin() + 4 * i, expected.rgba.begin() + 4 * i + 3, actual.rgba.begin() + 4 * i);
        const float a = expected.viewDepth[i], b = actual.viewDepth[i];
        const bool bothEmpty = std::isinf(a) && std::isinf(b);
        const double gap = bothEmpty ? 0.0 : std::abs(double(a) - double(b)) / std::min(double(a), double(b));
        if (same && (bothEmpty || gap <= 2e-6)) continue;
        if (!bothEmpty && gap <= 2e-6) ++d.ties;
        else {
            ++d.errors;
            d.worstGap = std::max(d.worstGap, std::isfinite(gap) ? gap : 1e30);
        }
    }
    return d;
}

class CullingGL : public ::testing::Test {
protected:
    static void SetUpTestSuite() { context = std::make_unique<gl::EglContext>(); }
    static void TearDownTestSuite() { context.reset(); }

    // Renders the path with "none" and with `settings`, each renderer keeping its state across
    // the path, and checks every frame. Returns the glyphs culled over the path.
    static std::uint64_t checkPath(gl::Scene& scene, const std::vector<protocol::Camera>& path, const gl::FrameSettings& settings, const std::string& name,
                                   double nearPlane = 0.0) {
        gl::FrameRenderer reference, culled;
        gl::FrameSettings none;
        none.culling = protocol::CullingMode::None;
        none.nearPlane = nearPlane;
        none.clip = settings.clip;
        none.splatThresholdPx = settings.splatThresholdPx;
        gl::FrameSettings s = settings;
        s.nearPlane = nearPlane;
        std::uint64_t culledGlyphs = 0;
        for (std::size_t f = 0; f < path.size(); ++f) {
            reference.render(scene, path[f], kWidth, kHeight, none);
            const gl::FrameStats stats = culled.render(scene, path[f], kWidth, kHeight, s);
            culledGlyphs += stats.culledByCell + stats.culledByHzb;
            const view::Image expected = reference.read(true), actual = culled.read(true);
            const FrameDiff d = compareFrames(expected, actual);
            const std::string frame = name + "-" + std::string(protocol::cullingModeName(s.culling)) +
                                      (s.cellTest == protocol::CellTestMethod::OcclusionQueries ? "-queries" : "") + (s.caching ? "" : "-uncached") + "-" +
                                      std::to_string(f);
            EXPECT_EQ(d.errors, 0u) << frame << ": pixels that culling changed (largest relative depth gap " << d.worstGap << ")";
            EXPECT_LE(d.ties, static_cast<std::uint64_t>(kWidth * kHeight / 2000)) << frame << ": equal-depth ties";
            if (d.errors > 0) test::compareImages(actual, expected, 0, 0, frame);
        }
        return culledGlyphs;
    }

    static std::vector<gl::FrameSettings> allModes() {
        std::vector<gl::FrameSettings> modes;
        for (protocol::CullingMode m : {protocol::CullingMode::Cell, protocol::CullingMode::Vertex, protocol::CullingMode::Both}) {
            gl::FrameSettings s;
            s.culling = m;
            modes.push_back(s);
        }
        gl::FrameSettings queries;
        queries.cellTest = protocol::CellTestMethod::OcclusionQueries;
        modes.push_back(queries);
        gl::FrameSettings uncached;
        uncached.caching = false;
        modes.push_back(uncached);
        return modes;
    }

    static inline std::unique_ptr<gl::EglContext> context;
};

std::vector<protocol::Camera> orbitPath(const protocol::Box3& box, protocol::ViewName start, int frames, double stepDegrees) {
    std::vector<protocol::Camera> path;
    protocol::Camera c = protocol::namedView(start, box, double(kWidth) / kHeight);
    for (int f = 0; f < frames; ++f) {
        path.push_back(c);
        c = protocol::orbit(c, glm::radians(stepDegrees), glm::radians(stepDegrees * 0.3));
    }
    return path;
}

TEST_F(CullingGL, DenseCrystalFromOutsideAlongAPathWithJumps) {
    gl::Scene scene(data::generateSynthetic({"crack", 60000, 2, 2.0}));
    std::vector<protocol::Camera> path = orbitPath(scene.bounds(), protocol::ViewName::Front, 4, 7.0);
    for (protocol::ViewName jump : {protocol::ViewName::Back, protocol::ViewName::Top, protocol::ViewName::Iso}) path.push_back(protocol::namedView(jump, scene.bounds(), double(kWidth) / kHeight));
    for (const gl::FrameSettings& s : allModes()) {
        const std::uint64_t culled = checkPath(scene, path, s, "crystal");
        // Of 7 x 60000 glyph-frames (the first frame has no occluders, three are jumps with
        // stale ones) per-glyph culling removes over a fifth. Whole cells of this thin slab
        // hide less: a box is only culled more than about two radii behind the occluders.
        const std::uint64_t expected = s.culling == protocol::CullingMode::Cell ? 5000u : 90000u;
        EXPECT_GT(culled, expected) << protocol::cullingModeName(s.culling);
    }
}

// A camera turning about its up axis through its target, as glyphcast-bench table8's orbits.
std::vector<protocol::Camera> turningPath(const protocol::Camera& start, int frames, double stepDegrees) {
    std::vector<protocol::Camera> path;
    for (int f = 0; f < frames; ++f) path.push_back(protocol::orbit(start, glm::radians(stepDegrees * f), 0.0));
    return path;
}

// A crystal of touching spheres shows deeper layers through one-pixel gaps, and a camera that
// moves opens gaps last frame's owners do not cover (docs/RENDERING.md, "A moving camera"):
// every hole-fill mode, with and without the second round and the pixel test, stays exact on
// 1- and 5-degree orbits; and with the default fill a moving frame culls about as much as a
// still one, where the paper's culling lets glyphs through the gaps (which shows the data has
// gaps at all).
TEST_F(CullingGL, TouchingSpheresOnOrbitsStayExact) {
    gl::Scene scene(data::generateSynthetic({"fcc", 30000, 1, 1.0}));
    const protocol::Camera start = protocol::namedView(protocol::ViewName::Iso, scene.bounds(), double(kWidth) / kHeight);
    gl::FrameRenderer still;
    gl::FrameStats held;
    for (int f = 0; f < 3; ++f) held = still.render(scene, start, kWidth, kHeight, gl::FrameSettings{});
    for (const double step : {1.0, 5.0}) {
        const std::vector<protocol::Camera> path = turningPath(start, 6, step);
        const std::string name = "fcc-" + std::to_string(static_cast<int>(step)) + "deg";
        // Every mode with the default fill; the other fills (and one round only) with "both".
        for (const gl::FrameSettings& s : allModes()) checkPath(scene, path, s, name);
        for (const gl::HoleFillMode fill : {gl::HoleFillMode::RunnersUp, gl::HoleFillMode::OwnerBlocks, gl::HoleFillMode::Off}) {
            for (const bool second : {true, false}) {
                if (fill == gl::HoleFillMode::RunnersUp && second) continue;  // the default, above
                if (fill == gl::HoleFillMode::Off && !second) continue;       // the second round needs a fill
                gl::FrameSettings s;
                s.holeFill = fill;
                s.secondRound = second;
                checkPath(scene, path, s, name + "-" + std::string(gl::holeFillModeName(fill)) + (second ? "" : "-one-round"));
            }
        }
        gl::FrameSettings texelsOnly;  // no pixel test after the culling pass
        texelsOnly.exactTest = false;
        checkPath(scene, path, texelsOnly, name + "-texels-only");
        for (const gl::HoleFillMode fill : {gl::HoleFillMode::RunnersUp, gl::HoleFillMode::Off}) {
            gl::FrameRenderer moving;
            gl::FrameSettings s;
            s.holeFill = fill;
            s.exactTest = fill != gl::HoleFillMode::Off;  // off: the paper's culling, tested by texels only
            std::uint64_t most = 0;
            for (std::size_t f = 0; f < path.size(); ++f) {
                const gl::FrameStats m = moving.render(scene, path[f], kWidth, kHeight, s);
                if (f >= 2) most = std::max(most, m.glyphsDrawn());
            }
            SCOPED_TRACE(testing::Message() << step << " degrees a frame, fill " << gl::holeFillModeName(fill) << ": at most " << most << " glyphs a frame, "
                                            << held.glyphsDrawn() << " with the camera held still");
            if (fill == gl::HoleFillMode::RunnersUp) EXPECT_LE(most, held.glyphsDrawn() * 3 / 2);
            else EXPECT_GT(most, held.glyphsDrawn() * 2);
        }
    }
}

// Clipped into: a slab cut open and a free plane through the crystal, whose cut faces show the
// layers under them through the gaps between the caps; culling stays exact on an orbit.
TEST_F(CullingGL, AClippedCrystalOnAnOrbitStaysExact) {
    gl::Scene scene(data::generateSynthetic({"fcc", 30000, 4, 1.0}));
    const protocol::Box3 b = scene.bounds();
    const glm::dvec3 centre = scene.origin() + 0.5 * (b.lo + b.hi);
    const protocol::Camera start = protocol::namedView(protocol::ViewName::Iso, b, double(kWidth) / kHeight);
    const std::vector<protocol::Camera> path = turningPath(start, 5, 3.0);
    gl::FrameSettings slab;
    slab.clip.slab = protocol::ClipSlab{0, centre.x - 3.3, centre.x + 2.1};
    slab.clip.cap = true;
    for (protocol::CullingMode m : {protocol::CullingMode::Cell, protocol::CullingMode::Both}) {
        slab.culling = m;
        checkPath(scene, path, slab, "fcc-slab");
    }
    gl::FrameSettings plane;  // through the centre, facing the camera: the near half goes
    const glm::dvec3 n = glm::normalize(start.eye - start.target);
    plane.clip.plane = protocol::ClipPlane{n, glm::dot(n, centre) + 0.37};
    for (const bool cap : {false, true}) {
        plane.clip.cap = cap;
        checkPath(scene, path, plane, cap ? "fcc-plane-capped" : "fcc-plane-whole");
    }
}

// Quantized positions: the culling pass decodes them, caching off re-sends the 16-bit offsets,
// and the refitted boxes keep culling conservative.
TEST_F(CullingGL, QuantizedPositionsCullExactlyToo) {
    gl::Scene scene(data::generateSynthetic({"crack", 60000, 2, 2.0}), {15, 15, 15}, data::PositionStorage::Quantized16);
    ASSERT_TRUE(scene.particles().isQuantized());
    std::vector<protocol::Camera> path = orbitPath(scene.bounds(), protocol::ViewName::Front, 3, 7.0);
    path.push_back(protocol::namedView(protocol::ViewName::Back, scene.bounds(), double(kWidth) / kHeight));
    for (const gl::FrameSettings& s : allModes()) {
        const std::uint64_t culled = checkPath(scene, path, s, "quantized");
        EXPECT_GT(culled, s.culling == protocol::CullingMode::Cell ? 2000u : 40000u) << protocol::cullingModeName(s.culling);
    }
}

// Sets over 8M particles are culled in several binding chunks, each with its own block listing
// and glyph pass. Chunks of 7,000 particles (not a multiple of a block, so blocks straddle
// chunk ends) run that path here: every mode stays exact, and so does 16-bit storage.
TEST_F(CullingGL, ManyBindingChunksCullExactlyToo) {
    for (data::PositionStorage storage : {data::PositionStorage::Float, data::PositionStorage::Quantized16}) {
        gl::Scene scene(data::generateSynthetic({"crack", 30000, 5, 2.0}), {15, 15, 15}, storage);
        std::vector<protocol::Camera> path = orbitPath(scene.bounds(), protocol::ViewName::Iso, 2, 9.0);
        path.push_back(protocol::namedView(protocol::ViewName::Top, scene.bounds(), double(kWidth) / kHeight));
        for (gl::FrameSettings s : allModes()) {
            s.cullChunkParticles = 7000;
            checkPath(scene, path, s, storage == data::PositionStorage::Float ? "chunks" : "chunks-16bit");
        }
        // The chunked "none" frame is the default one.
        gl::FrameRenderer a, b;
        gl::FrameSettings none, chunked;
        none.culling = chunked.culling = protocol::CullingMode::None;
        chunked.cullChunkParticles = 7000;
        a.render(scene, path[0], kWidth, kHeight, none);
        b.render(scene, path[0], kWidth, kHeight, chunked);
        const FrameDiff d = compareFrames(a.read(true), b.read(true));
        EXPECT_EQ(d.errors, 0u);
        EXPECT_LE(d.ties, static_cast<std::uint64_t>(kWidth * kHeight / 2000));
    }
}

// Glyph lists are sized by a batch, not by the data: a frame's candidates are culled and drawn
// in batches, the owners folded in after each one. Batches of 3,000 (not a multiple of a block)
// on 30,000 particles: every mode stays exact, "none" batched equals "none", and the owner list
// never holds more than a glyph a pixel.
TEST_F(CullingGL, ManyBatchesDrawExactlyToo) {
    gl::Scene scene(data::generateSynthetic({"fcc", 30000, 3, 1.0}));
    const protocol::Camera start = protocol::namedView(protocol::ViewName::Iso, scene.bounds(), double(kWidth) / kHeight);
    std::vector<protocol::Camera> path = turningPath(start, 3, 4.0);
    path.push_back(protocol::namedView(protocol::ViewName::Top, scene.bounds(), double(kWidth) / kHeight));
    for (gl::FrameSettings s : allModes()) {
        s.batchGlyphs = 3000;
        checkPath(scene, path, s, "batches");
    }
    gl::FrameRenderer a, b;
    gl::FrameSettings none, batched;
    none.culling = batched.culling = protocol::CullingMode::None;
    batched.batchGlyphs = 3000;
    a.render(scene, path[0], kWidth, kHeight, none);
    const gl::FrameStats stats = b.render(scene, path[0], kWidth, kHeight, batched);
    EXPECT_GE(stats.batches, 10u);  // batches end on block boundaries: 2,944 particles or fewer each
    const FrameDiff d = compareFrames(a.read(true), b.read(true));
    EXPECT_EQ(d.errors, 0u);
    EXPECT_LE(d.ties, static_cast<std::uint64_t>(kWidth * kHeight / 2000));
    EXPECT_LE(b.occluderCount(), static_cast<std::size_t>(kWidth * kHeight));
    EXPECT_EQ(b.occluderCount(), a.occluderCount());
}

TEST_F(CullingGL, SparsePlumeAndEmptyCells) {
    gl::Scene scene(data::generateSynthetic({"ablation", 40000, 3, 2.0}), {24, 24, 24});
    std::size_t empty = 0;
    for (const data::GridCell& c : scene.grid().cells()) empty += c.count == 0;
    EXPECT_GT(empty, 1000u);
    const std::vector<protocol::Camera> path = orbitPath(scene.bounds(), protocol::ViewName::Iso, 4, 20.0);
    for (const gl::FrameSettings& s : allModes()) checkPath(scene, path, s, "plume");
}

TEST_F(CullingGL, CameraAtTheEdgeAndInsideTheData) {
    gl::Scene scene(data::generateSynthetic({"random", 40000, 5, 2.0}), {10, 10, 10});
    const protocol::Box3 b = scene.bounds();
    const glm::dvec3 c = b.centre(), size = b.size();
    std::vector<protocol::Camera> path;
    protocol::Camera edge;
    edge.eye = glm::dvec3(c.x, c.y, b.hi.z);  // on the box face: cells cross the near plane
    edge.target = c;
    path.push_back(edge);
    protocol::Camera inside;
    inside.eye = c + glm::dvec3(0.1, 0.05, 0.2) * size;
    inside.target = c + glm::dvec3(-0.3, 0.0, 0.0) * size;
    inside.fovYDegrees = 70;
    path.push_back(inside);
    path.push_back(protocol::orbit(inside, 0.6, 0.2));
    path.push_back(edge);
    for (const gl::FrameSettings& s : allModes()) checkPath(scene, path, s, "inside", 0.05);
}

TEST_F(CullingGL, OneHugeParticleSpanningManyCells) {
    data::ParticleSet set = data::generateSynthetic({"crack", 40000, 7, 2.0});
    const protocol::Box3 b = set.centreBounds();
    set.radii.assign(set.size(), 1.43f);
    set.positions.push_back(glm::vec3(b.centre() + glm::dvec3(0, 0, b.size().z * 0.6)));
    set.radii.push_back(static_cast<float>(b.size().y * 0.3));
    gl::Scene scene(std::move(set));
    const std::vector<protocol::Camera> path = orbitPath(scene.bounds(), protocol::ViewName::Front, 4, 15.0);
    for (const gl::FrameSettings& s : allModes()) checkPath(scene, path, s, "huge");
}

TEST_F(CullingGL, FarViewOfSplats) {
    gl::Scene scene(data::generateSynthetic({"crack", 60000, 9, 2.0}));
    protocol::Camera far = protocol::namedView(protocol::ViewName::Iso, scene.bounds(), double(kWidth) / kHeight);
    far = protocol::dolly(far, 4.0);  // the glyphs become sub-pixel splats
    const std::vector<protocol::Camera> path = {far, protocol::orbit(far, 0.1, 0.05), protocol::orbit(far, 0.2, 0.1)};
    // A 1 px threshold (the default is half that): most of these glyphs are splats.
    constexpr float kThreshold = 1.0f;
    gl::FrameRenderer probe;
    gl::FrameSettings none;
    none.culling = protocol::CullingMode::None;
    none.splatThresholdPx = kThreshold;
    const gl::FrameStats s = probe.render(scene, far, kWidth, kHeight, none);
    EXPECT_GT(s.splatted, s.rayCast) << "the view is meant to be mostly splats";
    for (gl::FrameSettings m : allModes()) {
        m.splatThresholdPx = kThreshold;
        checkPath(scene, path, m, "splats");
    }
}

// Computed splats (SplatMode::Compute: splats.comp and a resolve), and splats drawn as GL_POINTS,
// give the image of splats drawn as quads: the
// same pixels, colours, depths and the same winner of equal depths, in the pre-pass and the
// glyph pass, with culling and without, on a far view of splats and a near one mixing them
// with ray-cast glyphs (threshold 3 px).
TEST_F(CullingGL, ComputedSplatsEqualRasterisedOnes) {
    gl::Scene scene(data::generateSynthetic({"random", 60000, 11, 2.0}));
    const protocol::Camera near = protocol::namedView(protocol::ViewName::Iso, scene.bounds(), double(kWidth) / kHeight);
    const protocol::Camera far = protocol::dolly(near, 4.0);
    for (const float threshold : {1.0f, 3.0f}) {
        const protocol::Camera start = threshold > 1.0f ? near : far;
        const std::vector<protocol::Camera> path = {start, protocol::orbit(start, 0.1, 0.05), protocol::orbit(start, 0.25, 0.1)};
        for (const auto& [mode, other] : {std::pair{protocol::CullingMode::None, gl::SplatMode::Compute}, std::pair{protocol::CullingMode::Both, gl::SplatMode::Compute},
                                          std::pair{protocol::CullingMode::Both, gl::SplatMode::Points}}) {
            gl::FrameRenderer raster, computed;
            gl::FrameSettings a, b;
            a.culling = b.culling = mode;
            a.splatThresholdPx = b.splatThresholdPx = threshold;
            a.splats = gl::SplatMode::Raster;
            b.splats = other;
            for (std::size_t f = 0; f < path.size(); ++f) {
                const gl::FrameStats sa = raster.render(scene, path[f], kWidth, kHeight, a);
                const gl::FrameStats sb = computed.render(scene, path[f], kWidth, kHeight, b);
                const std::string frame = std::string(protocol::cullingModeName(mode)) + (other == gl::SplatMode::Points ? " points " : " computed ") +
                                          std::to_string(threshold) + " px, frame " + std::to_string(f);
                EXPECT_GT(sa.splatted + sa.ownersDrawn, 500u) << frame << ": the view is meant to hold splats";
                EXPECT_EQ(sa.glyphsDrawn(), sb.glyphsDrawn()) << frame;
                const view::Image ia = raster.read(true), ib = computed.read(true);
                const FrameDiff d = compareFrames(ia, ib);
                EXPECT_EQ(d.errors, 0u) << frame << " (largest relative depth gap " << d.worstGap << ")";
                EXPECT_LE(d.ties, static_cast<std::uint64_t>(kWidth * kHeight / 2000)) << frame;
                EXPECT_TRUE(raster.readIds() == computed.readIds() || d.ties > 0) << frame << ": ids differ";
                if (d.errors > 0) test::compareImages(ib, ia, 0, 0, "splats-" + std::to_string(f));
            }
        }
    }
}

TEST_F(CullingGL, DepthPyramidKeepsTheFarthestOfEachBlock) {
    // Not powers of two (200 x 120: level 0 is padded to 256 x 128), odd level counts, one row.
    for (const glm::ivec2 frame : {glm::ivec2(200, 120), glm::ivec2(1, 1), glm::ivec2(5, 3), glm::ivec2(64, 2), glm::ivec2(3, 17)}) {
        const int w = frame.x, h = frame.y;
        SCOPED_TRACE(testing::Message() << w << " x " << h);
        gl::GBuffer gbuffer(w, h);
        std::vector<float> depth(static_cast<std::size_t>(w * h));
        std::mt19937 rng(3);
        for (float& d : depth) d = rng() % 5 == 0 ? 0.0f : static_cast<float>(rng() % 1000) / 1000.0f;
        glTextureSubImage2D(gbuffer.depth(), 0, 0, 0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data());
        gl::DepthPyramid pyramid;
        pyramid.build(gbuffer.depth(), w, h);
        glm::ivec2 size(1);
        while (size.x < w) size.x *= 2;
        while (size.y < h) size.y *= 2;
        ASSERT_EQ(pyramid.sizes().front(), size);
        ASSERT_EQ(pyramid.sizes().back(), glm::ivec2(1, 1));
        std::vector<float> level(static_cast<std::size_t>(size.x * size.y), 0.0f);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) level[static_cast<std::size_t>(y * size.x + x)] = depth[static_cast<std::size_t>(y * w + x)];
        for (int l = 0; l <= pyramid.maxLevel(); ++l) {
            EXPECT_EQ(pyramid.readLevel(l), level) << "level " << l;
            const glm::ivec2 next = glm::max(size / 2, glm::ivec2(1));
            std::vector<float> coarser(static_cast<std::size_t>(next.x * next.y));
            for (int y = 0; y < next.y; ++y)
                for (int x = 0; x < next.x; ++x) {
                    float m = 1.0f;
                    for (int dy = 0; dy < 2; ++dy)
                        for (int dx = 0; dx < 2; ++dx)
                            m = std::min(m, level[static_cast<std::size_t>(std::min(2 * y + dy, size.y - 1) * size.x + std::min(2 * x + dx, size.x - 1))]);
                    coarser[static_cast<std::size_t>(y * next.x + x)] = m;
                }
            level = coarser;
            size = next;
        }
    }
}

// Last frame's owners are drawn with the colours they were resolved with: switching the
// colouring must not leave them in the old one.
TEST_F(CullingGL, ChangingTheColouringRecolours) {
    data::ParticleSet set = data::generateSynthetic({"crack", 30000, 4, 2.0});
    data::ParticleAttribute scalar = data::ParticleAttribute::accumulating("x", set.positions.size());
    for (const glm::vec3& p : set.positions) scalar.append(p.x);
    scalar.finishRange();
    set.attribute = std::move(scalar);
    gl::Scene scene(std::move(set));
    const protocol::Camera cam = protocol::namedView(protocol::ViewName::Front, scene.bounds(), double(kWidth) / kHeight);
    gl::FrameRenderer culled, reference;
    gl::FrameSettings byScalar, plain, none;
    plain.colourByScalar = false;
    none.colourByScalar = false;
    none.culling = protocol::CullingMode::None;
    culled.render(scene, cam, kWidth, kHeight, byScalar);
    culled.render(scene, cam, kWidth, kHeight, byScalar);
    culled.render(scene, cam, kWidth, kHeight, plain);
    reference.render(scene, cam, kWidth, kHeight, none);
    const FrameDiff d = compareFrames(reference.read(true), culled.read(true));
    EXPECT_EQ(d.errors + d.ties, 0u);
}

// With cells of thousands of particles a crystal face hides whole blocks behind it, and those
// are counted apart (glyphcast-render prints them).
TEST_F(CullingGL, HiddenBlocksAreCounted) {
    gl::Scene scene(data::generateSynthetic({"crack", 60000, 2, 2.0}), {4, 4, 4});
    gl::FrameRenderer r;
    const protocol::Camera cam = protocol::namedView(protocol::ViewName::Front, scene.bounds(), double(kWidth) / kHeight);
    r.render(scene, cam, kWidth, kHeight, gl::FrameSettings{});
    const gl::FrameStats s = r.render(scene, cam, kWidth, kHeight, gl::FrameSettings{});
    EXPECT_GT(s.culledByBlock, 1000u);
    EXPECT_LE(s.culledByBlock, s.culledByHzb);
}

TEST_F(CullingGL, StatisticsAddUp) {
    gl::Scene scene(data::generateSynthetic({"crack", 60000, 2, 2.0}));
    gl::FrameRenderer r;
    const protocol::Camera cam = protocol::namedView(protocol::ViewName::Front, scene.bounds(), double(kWidth) / kHeight);
    r.render(scene, cam, kWidth, kHeight, gl::FrameSettings{});
    const gl::FrameStats s = r.render(scene, cam, kWidth, kHeight, gl::FrameSettings{});
    EXPECT_EQ(s.particles, 60000u);
    EXPECT_EQ(s.candidates + s.culledByCell, s.particles);
    // Last frame's owners are drawn first and skipped where the culling pass meets them.
    EXPECT_GT(s.ownersDrawn, 0u);
    EXPECT_LE(s.skippedOwners, s.ownersDrawn);
    EXPECT_EQ(s.rayCast + s.splatted + s.culledByHzb + s.culledByView + s.skippedOwners, s.candidates);
    EXPECT_LE(s.culledByBlock, s.culledByHzb);
    EXPECT_EQ(s.glyphsDrawn(), s.ownersDrawn + s.rayCast + s.splatted);
    EXPECT_LT(s.cellsVisible, s.cellsNonEmpty);
    EXPECT_GT(s.occluders, 0u);
    EXPECT_LT(s.occluders, s.glyphsDrawn());
    EXPECT_GT(s.gpuTotalMs, 0.0);
}

// Timesteps of one trajectory: a touching-sphere crystal whose atoms all move a little each
// timestep, written in a shuffled order each time (as LAMMPS writes them from its processors),
// keyed by id. Each timestep's scene takes the last one's pixel owners, by key, as its pre-pass:
// every frame equals the unculled image, and draws about as few glyphs as the still camera does
// once its owners are known, instead of starting cold.
TEST_F(CullingGL, OwnersCarriedAcrossTimestepsByKeyStayExactAndKeepTheCullingWarm) {
    const data::ParticleSet base = data::generateSynthetic({"fcc", 30000, 1, 1.0});
    for (const data::PositionStorage storage : {data::PositionStorage::Float, data::PositionStorage::Quantized16}) {
    SCOPED_TRACE(std::string(data::positionStorageName(storage)) + " positions");
    auto timestep = [&](int t) {
        data::ParticleSet s = base;
        s.keys.resize(s.size());
        std::mt19937 shuffle(static_cast<unsigned>(t) + 1);
        std::vector<std::uint32_t> order(s.size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<std::uint32_t>(i);
        std::shuffle(order.begin(), order.end(), shuffle);
        for (std::size_t i = 0; i < s.size(); ++i) {
            const std::uint32_t k = order[i];
            const float wobble = 0.08f * std::sin(0.37f * static_cast<float>(k) + 1.3f * static_cast<float>(t));
            s.positions[i] = base.positions[k] + glm::vec3(wobble, -wobble, 0.5f * wobble) + glm::vec3(0.05f * static_cast<float>(t), 0.0f, 0.0f);
            s.keys[i] = k + 7;  // ids need not start at 0
        }
        return std::make_unique<gl::Scene>(std::move(s), glm::ivec3(15), storage);
    };
    std::vector<std::unique_ptr<gl::Scene>> steps;
    for (int t = 0; t < 4; ++t) steps.push_back(timestep(t));
    ASSERT_NE(steps[0]->keys(), nullptr);
    const protocol::Camera camera = protocol::namedView(protocol::ViewName::Iso, steps[0]->bounds(), double(kWidth) / kHeight);
    gl::FrameRenderer reference, warm, cold;
    gl::FrameSettings none;
    none.culling = protocol::CullingMode::None;
    gl::FrameStats first = warm.render(*steps[0], camera, kWidth, kHeight, {});
    EXPECT_EQ(first.carriedOwners, 0u) << "a first frame has nothing to carry";
    for (int round = 0; round < 2; ++round)
        for (std::size_t t = 1; t < steps.size(); ++t) {
            SCOPED_TRACE(testing::Message() << "timestep " << t << ", round " << round);
            const gl::FrameStats stats = warm.render(*steps[t], camera, kWidth, kHeight, {});
            EXPECT_GT(stats.carriedOwners, first.occluders * 9 / 10) << "last timestep's owners, found by key";
            EXPECT_EQ(stats.ownersDrawn, stats.carriedOwners) << "drawn as the pre-pass";
            reference.render(*steps[t], camera, kWidth, kHeight, none);
            const FrameDiff d = compareFrames(reference.read(true), warm.read(true));
            EXPECT_EQ(d.errors, 0u) << "pixels the carried owners changed (largest relative depth gap " << d.worstGap << ")";
            EXPECT_LE(d.ties, static_cast<std::uint64_t>(kWidth * kHeight / 2000));
            if (d.errors > 0) test::compareImages(warm.read(true), reference.read(true), 0, 0, "carried-" + std::to_string(t));
            gl::FrameRenderer fresh;
            const gl::FrameStats coldStats = fresh.render(*steps[t], camera, kWidth, kHeight, {});
            EXPECT_EQ(coldStats.carriedOwners, 0u);
            EXPECT_LT(stats.rayCast + stats.splatted, coldStats.rayCast + coldStats.splatted) << "beyond the carried pre-pass, fewer glyphs are left than a cold start draws";
        }
    }
    // Without keys nothing is carried: a cold start, as before.
    data::ParticleSet keyed = base;
    keyed.keys.resize(keyed.size());
    std::iota(keyed.keys.begin(), keyed.keys.end(), 0u);
    gl::Scene withKeys(std::move(keyed)), unkeyed{data::ParticleSet(base)};
    const protocol::Camera camera = protocol::namedView(protocol::ViewName::Iso, withKeys.bounds(), double(kWidth) / kHeight);
    gl::FrameRenderer renderer;
    renderer.render(withKeys, camera, kWidth, kHeight, {});
    EXPECT_EQ(unkeyed.keys(), nullptr);
    EXPECT_EQ(renderer.render(unkeyed, camera, kWidth, kHeight, {}).carriedOwners, 0u);
}

// Timesteps gridded on the last one's layout (data::FrameLayout: gathered by key, boxes only):
// culled exactly, owners carried, and the picture of a timestep sorted afresh.
TEST_F(CullingGL, TimestepsOnAKeptLayoutDrawTheFreshlySortedPicture) {
    const data::ParticleSet base = data::generateSynthetic({"crack", 40000, 1, 1.0});
    auto timestep = [&](int t) {
        data::ParticleSet s = base;
        s.keys.resize(s.size());
        std::vector<std::uint32_t> order(s.size());
        std::iota(order.begin(), order.end(), 0u);
        std::shuffle(order.begin(), order.end(), std::mt19937(static_cast<unsigned>(t) + 5));
        for (std::size_t i = 0; i < s.size(); ++i) {
            const std::uint32_t k = order[i];
            const float wobble = 0.1f * std::sin(0.37f * static_cast<float>(k) + 1.3f * static_cast<float>(t));
            s.positions[i] = base.positions[k] + glm::vec3(wobble, 0.5f * wobble, -wobble);
            s.keys[i] = k;
        }
        return s;
    };
    data::PreparedFrame first = data::prepareFrame(timestep(0), glm::ivec3(15), data::PositionStorage::Float);
    data::FrameLayout like{first.keys, first.grid.layout()};
    auto shown = std::make_unique<gl::Scene>(std::move(first));
    const protocol::Camera camera = protocol::namedView(protocol::ViewName::Iso, shown->bounds(), double(kWidth) / kHeight);
    gl::FrameRenderer warm, reference, sorted;
    gl::FrameSettings none;
    none.culling = protocol::CullingMode::None;
    warm.render(*shown, camera, kWidth, kHeight, {});
    for (int t = 1; t <= 3; ++t) {
        SCOPED_TRACE(testing::Message() << "timestep " << t);
        data::PreparedFrame kept = data::prepareFrame(timestep(t), glm::ivec3(15), data::PositionStorage::Float, 0, &like);
        ASSERT_GT(kept.grid.reuses(), 0u) << "gridded on the last timestep's layout";
        like = data::FrameLayout{kept.keys, kept.grid.layout()};
        auto next = std::make_unique<gl::Scene>(std::move(kept));
        const gl::FrameStats stats = warm.render(*next, camera, kWidth, kHeight, {});
        EXPECT_GT(stats.carriedOwners, 0u) << "owners carried through the shared keys";
        reference.render(*next, camera, kWidth, kHeight, none);
        const FrameDiff d = compareFrames(reference.read(true), warm.read(true));
        EXPECT_EQ(d.errors, 0u) << "pixels the culling changed on a kept layout (largest relative depth gap " << d.worstGap << ")";
        EXPECT_LE(d.ties, static_cast<std::uint64_t>(kWidth * kHeight / 2000));
        gl::Scene fresh(timestep(t));
        sorted.render(fresh, camera, kWidth, kHeight, none);
        const FrameDiff f = compareFrames(sorted.read(true), reference.read(true));
        EXPECT_EQ(f.errors, 0u) << "a kept layout's picture against the freshly sorted one";
        EXPECT_LE(f.ties, static_cast<std::uint64_t>(kWidth * kHeight / 2000));
        shown = std::move(next);
    }
}

} // namespace
} // namespace glyphcast
