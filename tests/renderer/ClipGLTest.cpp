// Clipping (docs/RENDERING.md "Clip"): an axis slab and a free plane, spheres removed whole by
// their centres or cut open with flat caps, against the CPU reference with the same clip; a
// clip that changes under a warm view (last frame's owners drawn first) stays exact; cells and
// blocks wholly outside are never read.

#include "renderer/data/Synthetic.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/reference/CpuRaycaster.h"
#include "tests/support/GlSuite.h"
#include "tests/support/TestSupport.h"

#include <boost/json.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace glyphcast {
namespace {

const glm::vec3 kBackground(0.08f, 0.09f, 0.11f);
constexpr int kWidth = 256, kHeight = 192;

class ClipGL : public test::GlSuite {};

// 1500 spheres in a box, far from the origin in x (the clip's planes are shifted into the
// scene's frame like its positions).
data::ParticleSet spheres() {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-10.0f, 10.0f), r(0.5f, 1.4f);
    data::ParticleSet s;
    s.types = {{"a", 1.0f, {200, 80, 60, 255}}, {"b", 1.0f, {60, 120, 220, 255}}};
    for (int i = 0; i < 1500; ++i) {
        s.positions.emplace_back(u(rng), u(rng), u(rng));
        s.radii.push_back(r(rng));
        s.typeIds.push_back(static_cast<std::uint8_t>(i % 2));
    }
    s.origin = {1.0e5, 0.0, 0.0};
    return s;
}

protocol::Clip slab(int axis, double lo, double hi, bool cap) {
    protocol::Clip c;
    c.slab = protocol::ClipSlab{axis, lo, hi};
    c.cap = cap;
    return c;
}

protocol::Clip plane(glm::dvec3 normal, double offset, bool cap) {
    protocol::Clip c;
    c.plane = protocol::ClipPlane{glm::normalize(normal), offset};
    c.cap = cap;
    return c;
}

view::Image reference(const data::ParticleSet& s, const protocol::Camera& cam, const protocol::Clip& clip) {
    reference::ReferenceSettings rs;
    rs.background = glm::dvec3(kBackground);
    rs.nearPlane = protocol::fitClipRange(cam, s.sphereBounds()).nearPlane;
    rs.clip = clip;
    return reference::renderReference(s, cam, kWidth, kHeight, rs).image;
}

// The reference's picture within its usual tolerance (3 levels at silhouettes), where pixels
// that differ at the same depth are ties: where overlapping spheres are cut by one plane their
// caps coincide, and which shows there is the draw order's (the reference keeps the first).
void expectReference(const view::Image& got, const view::Image& want, const std::string& what) {
    SCOPED_TRACE(what);
    std::uint64_t errors = 0, ties = 0;
    for (std::size_t i = 0; i < want.viewDepth.size(); ++i) {
        int largest = 0;
        for (int c = 0; c < 3; ++c) largest = std::max(largest, std::abs(int(got.rgba[4 * i + c]) - int(want.rgba[4 * i + c])));
        if (largest <= 3) continue;
        const double a = got.viewDepth[i], b = want.viewDepth[i];
        if (std::isfinite(a) && std::isfinite(b) && std::abs(a - b) <= 1e-4 * std::min(a, b)) ++ties;
        else ++errors;
    }
    EXPECT_LE(errors, static_cast<std::uint64_t>(kWidth * kHeight / 200));
    EXPECT_LE(ties, static_cast<std::uint64_t>(kWidth * kHeight / 25)) << "coinciding caps";
    if (errors > static_cast<std::uint64_t>(kWidth * kHeight / 200)) test::compareImages(got, want, 3, 0, "clip-" + what);
}

TEST_F(ClipGL, SlabsAndPlanesWholeOrCutOpenEqualTheReference) {
    const data::ParticleSet s = spheres();
    gl::Scene scene{data::ParticleSet(s)};
    const protocol::Camera cam = test::lookAt(s.origin + glm::dvec3(18, 14, 30), s.origin, 40);
    const view::Image unclipped = reference(s, cam, {});
    struct Case {
        const char* name;
        protocol::Clip clip;
    };
    const double x0 = s.origin.x;
    protocol::Clip both = slab(1, -4.0, 6.0, true);
    both.plane = protocol::ClipPlane{glm::normalize(glm::dvec3(1, 0.3, 1)), glm::dot(glm::normalize(glm::dvec3(1, 0.3, 1)), s.origin) + 1.5};
    for (const Case& c : {Case{"slab-x-whole", slab(0, x0 - 3.0, x0 + 4.0, false)}, Case{"slab-x-capped", slab(0, x0 - 3.0, x0 + 4.0, true)},
                          Case{"slab-z-capped", slab(2, -2.5, 2.5, true)},
                          Case{"plane-whole", plane({1, 1, 2}, glm::dot(glm::normalize(glm::dvec3(1, 1, 2)), s.origin), false)},
                          Case{"plane-capped", plane({1, 1, 2}, glm::dot(glm::normalize(glm::dvec3(1, 1, 2)), s.origin), true)},
                          Case{"slab-and-plane-capped", both}}) {
        gl::FrameSettings fs;
        fs.background = kBackground;
        fs.clip = c.clip;
        gl::FrameRenderer fresh(test::testEngine());
        const gl::FrameStats stats = fresh.render(scene, cam, kWidth, kHeight, fs);
        const view::Image want = reference(s, cam, c.clip);
        expectReference(fresh.read(true), want, c.name);
        EXPECT_GT(test::compareImages(want, unclipped, 10, 0, "").differing, static_cast<std::uint64_t>(kWidth * kHeight / 50)) << c.name << ": the clip shows";
        if (!test::cpuEngine()) {
            EXPECT_GT(stats.culledByClip, 0u) << c.name;
        }
        // By centre: no pixel shows a sphere whose centre lies outside.
        if (!c.clip.cap) {
            const protocol::ClipPlanes planes = protocol::clipPlanes(c.clip);
            std::uint64_t outside = 0;
            for (std::uint32_t id : fresh.readIds()) {
                if (id == 0) continue;
                const glm::dvec3 p = scene.origin() + glm::dvec3(scene.particles().positionOf(id - 1));
                for (int k = 0; k < planes.count; ++k) outside += glm::dot(planes.planes[k].normal, p) > planes.planes[k].offset + 1e-3;
            }
            EXPECT_EQ(outside, 0u) << c.name;
        }
    }
    // Cut open differs from whole: the caps show.
    EXPECT_GT(test::compareImages(reference(s, cam, slab(0, x0 - 3.0, x0 + 4.0, true)), reference(s, cam, slab(0, x0 - 3.0, x0 + 4.0, false)), 10, 0, "")
                  .differing,
              static_cast<std::uint64_t>(kWidth * kHeight / 100));
}

// A warm view whose clip changes: its owners from before (drawn first) are clipped as they are
// drawn, so every frame equals the reference of its own clip, and dropping the clip brings back
// what it removed.
TEST_F(ClipGL, AClipChangingUnderAWarmViewStaysExact) {
    const data::ParticleSet s = spheres();
    gl::Scene scene{data::ParticleSet(s)};
    const protocol::Camera cam = test::lookAt(s.origin + glm::dvec3(-20, 10, 28), s.origin, 40);
    gl::FrameRenderer warm(test::testEngine());
    gl::FrameSettings fs;
    fs.background = kBackground;
    warm.render(scene, cam, kWidth, kHeight, fs);
    const gl::FrameStats settled = warm.render(scene, cam, kWidth, kHeight, fs);
    if (!test::cpuEngine()) {
        ASSERT_GT(settled.ownersDrawn, 0u);
    }
    const double x0 = s.origin.x;
    for (const protocol::Clip& clip : {slab(0, x0 - 5.0, x0 + 2.0, true), slab(0, x0 - 5.0, x0 + 1.0, true), slab(0, x0 - 5.0, x0 + 1.0, false),
                                       plane({0, 0, 1}, 0.5, true), protocol::Clip{}}) {
        fs.clip = clip;
        for (int frame = 0; frame < 2; ++frame) {
            warm.render(scene, cam, kWidth, kHeight, fs);
            expectReference(warm.read(true), reference(s, cam, clip), protocol::clipToJson(clip) + " frame " + std::to_string(frame));
        }
    }
}

// Cells and blocks wholly outside are dropped before any test, in every culling mode: a thin
// slab into a crystal reads few of its particles, and the picture is that of "none".
TEST_F(ClipGL, ASlabIntoACrystalReadsOnlyWhatItKeeps) {
    if (test::cpuEngine()) GTEST_SKIP() << "what the GL path's culling reads: the CPU renderer reads no cells";
    gl::Scene scene(data::generateSynthetic({"fcc", 30000, 2, 1.0}));
    const protocol::Box3 b = scene.bounds();
    const protocol::Camera cam = protocol::namedView(protocol::ViewName::Iso, b, double(kWidth) / kHeight);
    const double mid = scene.origin().x + 0.5 * (b.lo.x + b.hi.x), width = 0.1 * (b.hi.x - b.lo.x);
    gl::FrameSettings whole;
    gl::FrameRenderer unclipped;
    unclipped.render(scene, cam, kWidth, kHeight, whole);
    const gl::FrameStats all = unclipped.render(scene, cam, kWidth, kHeight, whole);
    for (protocol::CullingMode mode : {protocol::CullingMode::None, protocol::CullingMode::Both}) {
        gl::FrameSettings fs;
        fs.culling = mode;
        fs.clip = slab(0, mid - width, mid + width, true);
        gl::FrameRenderer r;
        r.render(scene, cam, kWidth, kHeight, fs);
        const gl::FrameStats st = r.render(scene, cam, kWidth, kHeight, fs);
        SCOPED_TRACE(protocol::cullingModeName(mode));
        EXPECT_GT(st.cellsClipped, 0u);
        EXPECT_LT(st.candidates, scene.particles().size() / 2) << "cells outside are never read";
        EXPECT_GT(st.culledByClip, scene.particles().size() / 2);
        if (mode == protocol::CullingMode::Both) {
            EXPECT_LE(st.candidates, all.candidates * 2) << "clipping into the crystal costs no more than its outside";
            gl::FrameSettings none = fs;
            none.culling = protocol::CullingMode::None;
            gl::FrameRenderer n;
            n.render(scene, cam, kWidth, kHeight, none);
            EXPECT_LE(test::compareImages(r.read(), n.read(), 0, kWidth * kHeight / 2000, "clip-crystal").differing, static_cast<std::uint64_t>(kWidth * kHeight / 2000))
                << "culling a clipped crystal changes nothing (but equal-depth ties)";
        }
    }
}

TEST(Clip, PlanesBoxesAndJson) {
    const protocol::ClipPlanes p = protocol::clipPlanes(slab(1, -1.0, 2.0, false));
    ASSERT_EQ(p.count, 2);
    EXPECT_TRUE(protocol::outside(p, protocol::Box3{{0, 2.5, 0}, {1, 3, 1}}));
    EXPECT_TRUE(protocol::outside(p, protocol::Box3{{0, -3, 0}, {1, -1.5, 1}}));
    EXPECT_FALSE(protocol::outside(p, protocol::Box3{{0, 1.5, 0}, {1, 3, 1}}));
    const protocol::ClipPlanes moved = protocol::shifted(p, {0, 10, 0});
    EXPECT_DOUBLE_EQ(moved.planes[0].offset, -8.0);
    EXPECT_DOUBLE_EQ(moved.planes[1].offset, 11.0);
    protocol::Clip c = slab(2, -1.5, 4.0, true);
    c.plane = protocol::ClipPlane{{0, 0.6, 0.8}, 3.0};
    auto parse = [](const std::string& text) { return protocol::readClip(boost::json::parse(text)); };
    const auto back = parse(protocol::clipToJson(c));
    ASSERT_TRUE(std::holds_alternative<protocol::Clip>(back));
    EXPECT_EQ(std::get<protocol::Clip>(back), c);
    EXPECT_FALSE(std::get<protocol::Clip>(parse("null")).active());
    const auto normalised = parse(R"({"plane": {"normal": [0, 0, 2], "offset": 1}})");
    EXPECT_EQ(std::get<protocol::Clip>(normalised).plane->normal, glm::dvec3(0, 0, 1));
    for (const char* bad : {R"({"slab": {"axis": "w", "range": [0, 1]}})", R"({"slab": {"axis": "x", "range": [2, 1]}})", R"({"slab": {"axis": "x"}})",
                            R"({"plane": {"normal": [0, 0, 0], "offset": 1}})", R"({"plane": {"normal": [0, 0, 1], "offset": "1"}})",
                            R"({"cap": 1})", R"({"slab": null, "box": 1})", R"([1, 2])"}) {
        const auto r = parse(bad);
        ASSERT_TRUE(std::holds_alternative<std::string>(r)) << bad;
        EXPECT_NE(std::get<std::string>(r).find("clip"), std::string::npos) << std::get<std::string>(r);
    }
}

} // namespace
} // namespace glyphcast
