// The CPU renderer's ray caster (renderer/cpu) against the double-precision CPU reference, with
// no GL: which particle each pixel shows and at what depth. The shaded pictures of both engines
// are compared in the GL suites (CpuEngineGLTest).

#include "renderer/cpu/RayCaster.h"
#include "renderer/cpu/SphereTree.h"
#include "renderer/cpu/TileOrder.h"
#include "renderer/data/CellGrid.h"
#include "renderer/data/Synthetic.h"
#include "renderer/reference/CpuRaycaster.h"
#include "renderer/view/ViewParams.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace glyphcast {
namespace {

protocol::Camera lookAt(glm::dvec3 eye, glm::dvec3 target, double fov = 30.0) {
    protocol::Camera c;
    c.eye = eye;
    c.target = target;
    c.fovYDegrees = fov;
    return c;
}

// A set sorted into its grid, with its tree.
struct Prepared {
    data::ParticleSet set;
    data::CellGrid grid;
    cpu::SphereTree tree;
};

Prepared prepare(data::ParticleSet set, glm::ivec3 resolution = {6, 6, 6}, bool quantize = false) {
    Prepared p;
    p.set = std::move(set);
    data::GridBuildOptions options;
    options.quantize = quantize;
    p.grid = data::CellGrid::build(p.set, resolution, options);
    p.tree = cpu::SphereTree::build(p.set, p.grid);
    return p;
}

struct Settings {
    protocol::Clip clip;
    protocol::TypeLook look;
    std::array<std::uint32_t, 8> hidden{};
};

// How the cast and the reference differ: pixels that show another particle (or one shows none)
// where the two depths differ (a real difference, at most a silhouette's rounding) or agree
// (an equal-depth tie), and the largest relative depth error where both show the same one.
struct Agreement {
    std::uint64_t covered = 0, other = 0, ties = 0;
    double depthError = 0;
};

Agreement compare(const Prepared& p, const protocol::Camera& camera, int w, int h, const Settings& s = {}) {
    const double nearPlane = protocol::fitClipRange(camera, p.set.localSphereBounds()).nearPlane;
    view::ViewParams v = view::makeViewParams(camera, {nearPlane, nearPlane * 1e7}, w, h);
    view::setClip(v, protocol::clipPlanes(s.clip), camera);
    const cpu::CastLook look = cpu::makeCastLook(p.set, s.look, s.hidden, p.set.maxRadius());
    view::GBufferLayers layers;
    cpu::RayCaster().cast(p.tree, p.set, look, v, false, layers);

    reference::ReferenceSettings rs;
    rs.splatThresholdPx = 0.0;  // the CPU renderer ray casts every glyph: a ray a pixel, as here
    rs.nearPlane = nearPlane;
    rs.clip = s.clip;
    rs.look = s.look;
    rs.hiddenTypes = s.hidden;
    const reference::ReferenceImage ref = reference::renderReference(p.set, camera, w, h, rs);

    Agreement a;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t top = static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
            const std::size_t gl = static_cast<std::size_t>(h - 1 - y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
            const std::int64_t want = ref.ids[top];
            const std::int64_t got = static_cast<std::int64_t>(layers.ids[gl]) - 1;
            const double wantW = ref.image.viewDepth[top];
            const double gotW = layers.depth[gl] > 0 ? nearPlane / layers.depth[gl] : INFINITY;
            if (want >= 0) ++a.covered;
            if (want == got) {
                if (want >= 0) a.depthError = std::max(a.depthError, std::abs(gotW - wantW) / wantW);
                continue;
            }
            if (want >= 0 && got >= 0 && std::abs(gotW - wantW) <= 2e-6 * wantW) ++a.ties;
            else ++a.other;
        }
    return a;
}

// Silhouette pixels where float and double disagree on a grazing ray: a few per thousand.
// Depths agree to float's rounding (more where the eye is close to a sphere's surface: the
// quadratic's root there is a small difference of large terms, in the GL path too).
void expectAgrees(const Agreement& a, double otherShare = 2e-3, double depthError = 3e-5) {
    EXPECT_GT(a.covered, 0u);
    EXPECT_LE(static_cast<double>(a.other), otherShare * static_cast<double>(a.covered) + 2) << a.other << " of " << a.covered << " pixels differ";
    EXPECT_LT(a.depthError, depthError);
}

data::ParticleSet synthetic(const std::string& kind, std::uint64_t n) {
    data::SyntheticParams p;
    p.kind = kind;
    p.count = n;
    return data::generateSynthetic(p);
}

protocol::Camera framing(const data::ParticleSet& set, glm::dvec3 direction, double distance = 1.6) {
    const protocol::Box3 b = set.localSphereBounds();
    const glm::dvec3 c = b.centre();
    const double r = glm::length(b.hi - b.lo) * 0.5;
    return lookAt(c + glm::normalize(direction) * r * distance / std::sin(glm::radians(15.0)) * 0.5, c);
}

TEST(SphereTree, EveryParticleIsInExactlyOneLeafWhoseBoxHoldsItsSphere) {
    Prepared p = prepare(synthetic("liquid", 20000));
    std::vector<int> seen(p.set.size(), 0);
    std::vector<std::uint32_t> stack{p.tree.root()};
    while (!stack.empty()) {
        const cpu::SphereTree::Node& n = p.tree.nodes()[stack.back()];
        stack.pop_back();
        for (unsigned k = 0; k < cpu::SphereTree::kWidth; ++k) {
            const std::uint32_t meta = n.meta[k];
            if (meta == cpu::SphereTree::kEmptyMeta) continue;
            if (cpu::SphereTree::leafCount(meta) == cpu::SphereTree::kInner) {
                stack.push_back(n.child[k]);
                continue;
            }
            for (std::uint32_t i = n.child[k]; i < n.child[k] + cpu::SphereTree::leafCount(meta); ++i) {
                ++seen[i];
                const glm::vec3 c = p.set.positionOf(i);
                const float r = p.set.radiusOf(i);
                for (int a = 0; a < 3; ++a) {
                    ASSERT_LE(n.lo[a][k], c[a] - r);
                    ASSERT_GE(n.hi[a][k], c[a] + r);
                }
            }
        }
    }
    for (std::size_t i = 0; i < seen.size(); ++i) ASSERT_EQ(seen[i], 1) << i;
    // Bytes a particle: a 256 B node holds 8 leaves of 8, so about 4.6 B on big sets; here cells
    // of ~90 particles leave nodes part empty.
    EXPECT_LT(static_cast<double>(p.tree.bytes()) / static_cast<double>(p.set.size()), 10.0);
}

TEST(TileOrder, EveryTileOnceInMortonBlocks) {
    for (const auto& [tx, ty] : {std::pair{128, 96}, std::pair{5, 3}, std::pair{1, 1}, std::pair{37, 2}}) {
        const std::vector<std::uint32_t> order = cpu::mortonTileOrder(tx, ty);
        ASSERT_EQ(order.size(), static_cast<std::size_t>(tx * ty));
        std::vector<int> seen(order.size(), 0);
        for (std::uint32_t t : order) ++seen.at(t);
        EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), tx * ty);
    }
    // In a square of a power of two, the first four tiles are a 2 x 2 block.
    const std::vector<std::uint32_t> order = cpu::mortonTileOrder(4, 4);
    EXPECT_EQ(std::vector<std::uint32_t>(order.begin(), order.begin() + 4), (std::vector<std::uint32_t>{0, 1, 4, 5}));
}

TEST(RayCaster, ACrystalMatchesTheReference) {
    Prepared p = prepare(synthetic("fcc", 30000));
    for (glm::dvec3 d : {glm::dvec3(1, 0.75, 0.55), glm::dvec3(0, 0, 1), glm::dvec3(-1, 0.2, -0.3)}) {
        const Agreement a = compare(p, framing(p.set, d), 160, 120);
        expectAgrees(a);
    }
}

TEST(RayCaster, ALiquidOfOwnRadiiAndTypesMatchesTheReference) {
    Prepared p = prepare(synthetic("liquid", 30000));
    ASSERT_FALSE(p.set.radii.empty());
    expectAgrees(compare(p, framing(p.set, {0.3, -1, 0.4}), 150, 150));
}

TEST(RayCaster, SixteenBitPositionsMatchTheReferenceOfTheDecodedSet) {
    Prepared p = prepare(synthetic("crack", 40000), {8, 8, 8}, true);
    ASSERT_TRUE(p.set.isQuantized());
    expectAgrees(compare(p, framing(p.set, {0.2, 0.4, 1}), 160, 100));
}

TEST(RayCaster, HiddenTypesLookAndClipMatchTheReference) {
    Prepared p = prepare(synthetic("ablation", 30000));
    const protocol::Camera cam = framing(p.set, {1, 0.5, 0.8});
    Settings hidden;
    hidden.hidden[0] = 1u;  // the crystal: the plume alone
    expectAgrees(compare(p, cam, 140, 100, hidden));
    Settings bigger;
    bigger.look.radiusScale = 1.7;
    expectAgrees(compare(p, cam, 140, 100, bigger));
    const protocol::Box3 b = p.set.localCentreBounds();
    for (bool cap : {false, true}) {
        Settings slab;
        slab.clip.slab = protocol::ClipSlab{0, b.lo.x + 0.3 * (b.hi.x - b.lo.x), b.lo.x + 0.6 * (b.hi.x - b.lo.x)};
        slab.clip.cap = cap;
        expectAgrees(compare(p, cam, 140, 100, slab));
    }
}

TEST(RayCaster, ACameraInsideTheDataShowsWhatTheNearPlaneCuts) {
    Prepared p = prepare(synthetic("liquid", 20000));
    const protocol::Box3 b = p.set.localCentreBounds();
    const glm::dvec3 c = b.centre();
    expectAgrees(compare(p, lookAt(c, c + glm::dvec3(1, 0.3, 0.2), 70), 120, 90), 2e-3, 1e-4);
}

TEST(RayCaster, TiesGoToTheLowerIndexAsInTheReference) {
    // Two spheres at one place: the reference draws the first, and so must the cast.
    data::ParticleSet s;
    s.positions = {{0, 0, 0}, {0, 0, 0}, {3, 0, 0}};
    s.types = {data::ParticleType{"a", 1.0f, {200, 50, 50, 255}}};
    Prepared p = prepare(std::move(s), {1, 1, 1});
    const Agreement a = compare(p, lookAt({1, 1, 12}, {1, 0, 0}), 80, 60);
    EXPECT_EQ(a.other, 0u);
    EXPECT_EQ(a.ties, 0u);
}

TEST(RayCaster, AnImageOfOddSizeIsCoveredToItsEdges) {
    Prepared p = prepare(synthetic("fcc", 8000));
    expectAgrees(compare(p, framing(p.set, {1, 1, 1}, 1.0), 37, 29));
    expectAgrees(compare(p, framing(p.set, {1, 1, 1}, 1.0), 1, 1), 1.0);
}

TEST(RayCaster, ARefitAfterSmallMovesMatchesAFreshBuild) {
    Prepared p = prepare(synthetic("liquid", 20000));
    std::mt19937 rng(3);
    std::normal_distribution<float> move(0.0f, 0.05f);
    for (glm::vec3& x : p.set.positions) x += glm::vec3(move(rng), move(rng), move(rng));
    EXPECT_TRUE(p.tree.fits(p.grid));
    p.tree.refit(p.set, p.grid);
    expectAgrees(compare(p, framing(p.set, {1, 0.2, 0.1}), 120, 120));
}

} // namespace
} // namespace glyphcast
