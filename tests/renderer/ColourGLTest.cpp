// Colouring in shading: a scene coloured by any column through any map and range, against the
// CPU reference with the same; a change of column recolours last frame's owners in place (the
// culling keeps them) and gives the picture a fresh renderer gives; a change of map or range
// changes nothing the culling did.

#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/ScalarColumn.h"
#include "renderer/reference/CpuRaycaster.h"
#include "renderer/view/ColourMaps.h"
#include "tests/support/GlSuite.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <random>

namespace glyphcast {
namespace {

const glm::vec3 kBackground(0.08f, 0.09f, 0.11f);
constexpr int kWidth = 256, kHeight = 192;

class ColourGL : public test::GlSuite {};

// 600 spheres in a box, two types, keys their places; values: a smooth field, some NaN.
data::ParticleSet spheres() {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-10.0f, 10.0f), r(0.4f, 1.3f);
    data::ParticleSet s;
    s.types = {{"a", 1.0f, {200, 80, 60, 255}}, {"b", 1.0f, {60, 120, 220, 255}}};
    for (int i = 0; i < 600; ++i) {
        s.positions.emplace_back(u(rng), u(rng), u(rng));
        s.radii.push_back(r(rng));
        s.typeIds.push_back(static_cast<std::uint8_t>(i % 2));
    }
    s.keys.resize(s.size());
    std::iota(s.keys.begin(), s.keys.end(), 0u);
    return s;
}

data::ParticleAttribute field(const data::ParticleSet& s, const std::string& name, float scale) {
    data::ParticleAttribute a = data::ParticleAttribute::accumulating(name, s.size());
    for (std::size_t i = 0; i < s.size(); ++i)
        a.append(i % 37 == 0 ? std::numeric_limits<float>::quiet_NaN() : scale * (s.positions[i].x + 0.5f * s.positions[i].y));
    a.finishRange();
    return a;
}

reference::ReferenceImage reference(const data::ParticleSet& set, const protocol::Camera& camera, view::ColourMap map = view::ColourMap::Viridis,
                                    std::optional<glm::dvec2> range = std::nullopt) {
    reference::ReferenceSettings rs;
    rs.background = glm::dvec3(kBackground);
    rs.nearPlane = protocol::fitClipRange(camera, set.sphereBounds()).nearPlane;
    rs.colourMap = map;
    rs.colourRange = range;
    return reference::renderReference(set, camera, kWidth, kHeight, rs);
}

// `values` (in the file's order) as a column of `scene`, in its order (through its keys).
std::unique_ptr<gl::ScalarColumn> columnFor(const gl::Scene& scene, const data::ParticleAttribute& values) {
    data::ParticleArray<float> sorted(scene.particles().size());
    for (std::size_t i = 0; i < sorted.size(); ++i) sorted[i] = values.values[scene.keys()->keyOf[i]];
    return std::make_unique<gl::ScalarColumn>(values.name, sorted, values.min, values.max, scene.keys());
}

TEST_F(ColourGL, EveryMapAndRangeMatchesTheReference) {
    data::ParticleSet s = spheres();
    s.attribute = field(s, "phi", 1.0f);
    gl::Scene scene{data::ParticleSet(s)};
    ASSERT_TRUE(scene.ownColumn());
    const protocol::Camera cam = protocol::namedView(protocol::ViewName::Iso, scene.bounds(), double(kWidth) / kHeight);
    struct Case {
        view::ColourMap map;
        std::optional<glm::dvec2> range;
    };
    for (const Case& c : {Case{view::ColourMap::Viridis, std::nullopt}, Case{view::ColourMap::Coolwarm, glm::dvec2(-4, 4)},
                          Case{view::ColourMap::Categorical, std::nullopt}, Case{view::ColourMap::Viridis, glm::dvec2(3, 3)}}) {
        const std::string what = std::string(view::colourMapName(c.map)) + (c.range ? " fixed" : " auto");
        SCOPED_TRACE(what);
        gl::FrameSettings fs;
        fs.background = kBackground;
        fs.colourMap = c.map;
        if (c.range) fs.colourRange = glm::vec2(*c.range);
        renderer->render(scene, cam, kWidth, kHeight, fs);
        const test::ImageDiff d = test::compareImages(renderer->read(), reference(s, cam, c.map, c.range).image, 3, kWidth * kHeight / 200, "colour-" + what);
        EXPECT_LE(d.differing, static_cast<std::uint64_t>(kWidth * kHeight / 200)) << "largest difference " << d.largest;
    }
    // The maps differ from one another (a map that fell back to another would pass the above).
    gl::FrameSettings viridis, coolwarm;
    coolwarm.colourMap = view::ColourMap::Coolwarm;
    renderer->render(scene, cam, kWidth, kHeight, viridis);
    const view::Image a = renderer->read();
    renderer->render(scene, cam, kWidth, kHeight, coolwarm);
    EXPECT_GT(test::compareImages(renderer->read(), a, 20, 0, "").differing, static_cast<std::uint64_t>(kWidth * kHeight / 20));
}

TEST_F(ColourGL, AnotherColumnRecoloursTheOwnersAndKeepsThem) {
    const data::ParticleSet s = spheres();
    gl::Scene scene{data::ParticleSet(s)};
    EXPECT_FALSE(scene.ownColumn());
    const data::ParticleAttribute phi = field(s, "phi", 1.0f), psi = field(s, "psi", -0.3f);
    const auto a = columnFor(scene, phi), b = columnFor(scene, psi);
    const protocol::Camera cam = protocol::namedView(protocol::ViewName::Iso, scene.bounds(), double(kWidth) / kHeight);
    gl::FrameRenderer warm(test::testEngine());
    gl::FrameSettings fs;
    fs.background = kBackground;
    fs.column = a.get();
    warm.render(scene, cam, kWidth, kHeight, fs);
    const gl::FrameStats settled = warm.render(scene, cam, kWidth, kHeight, fs);
    const bool gl = !test::cpuEngine();  // owners are the GL path's: the CPU renderer keeps none
    if (gl) {
        ASSERT_GT(settled.ownersDrawn, 0u);
    }
    auto expect = [&](const data::ParticleSet& withColumn, view::ColourMap map, const char* what) {
        SCOPED_TRACE(what);
        const test::ImageDiff d = test::compareImages(warm.read(), reference(withColumn, cam, map).image, 3, kWidth * kHeight / 200, std::string("switch-") + what);
        EXPECT_LE(d.differing, static_cast<std::uint64_t>(kWidth * kHeight / 200)) << "largest difference " << d.largest;
        gl::FrameRenderer fresh(test::testEngine());  // what a renderer that never saw the other colouring draws
        fresh.render(scene, cam, kWidth, kHeight, fs);
        EXPECT_EQ(test::compareImages(warm.read(), fresh.read(), 0, 0, "").differing, 0u);
    };
    data::ParticleSet withPsi = s;
    withPsi.attribute = psi;
    fs.column = b.get();
    const gl::FrameStats switched = warm.render(scene, cam, kWidth, kHeight, fs);
    if (gl) {
        EXPECT_EQ(switched.ownersDrawn, settled.ownersDrawn) << "the owners were kept, recoloured";
        EXPECT_EQ(switched.fillParticles, settled.fillParticles) << "no first-frame seeding";
    }
    expect(withPsi, view::ColourMap::Viridis, "to psi");
    fs.colourMap = view::ColourMap::Coolwarm;
    const gl::FrameStats remapped = warm.render(scene, cam, kWidth, kHeight, fs);
    if (gl) {
        EXPECT_EQ(remapped.ownersDrawn, settled.ownersDrawn);
        EXPECT_EQ(remapped.glyphsDrawn(), switched.glyphsDrawn()) << "a map is shading only";
    }
    expect(withPsi, view::ColourMap::Coolwarm, "coolwarm");
    fs.column = nullptr;  // the type colours again
    fs.colourMap = view::ColourMap::Viridis;
    const gl::FrameStats types = warm.render(scene, cam, kWidth, kHeight, fs);
    if (gl) {
        EXPECT_EQ(types.ownersDrawn, settled.ownersDrawn);
    }
    expect(s, view::ColourMap::Viridis, "types");
    EXPECT_FLOAT_EQ(b->valueAt(0), psi.values[scene.keys()->keyOf[0]]) << "a pick reads a column's value back";
}

// A hidden type is neither drawn nor an occluder: what it hid shows, as the reference without
// it draws; the culling of the view starts afresh and stays exact; shown again, it is back.
TEST_F(ColourGL, AHiddenTypeIsNeitherDrawnNorAnOccluder) {
    data::ParticleSet s = spheres();
    for (std::size_t i = 0; i < s.size(); ++i) s.positions[i].z = s.typeIds[i] == 0 ? 6.0f + 0.1f * s.positions[i].z : -6.0f + 0.1f * s.positions[i].z;
    gl::Scene scene{data::ParticleSet(s)};
    protocol::Camera cam;
    cam.eye = {0, 0, 40};
    cam.target = {0, 0, 0};
    cam.fovYDegrees = 40;
    gl::FrameRenderer warm(test::testEngine());
    gl::FrameSettings fs;
    fs.background = kBackground;
    warm.render(scene, cam, kWidth, kHeight, fs);
    warm.render(scene, cam, kWidth, kHeight, fs);
    auto check = [&](const char* what) {
        SCOPED_TRACE(what);
        reference::ReferenceSettings rs;
        rs.background = glm::dvec3(kBackground);
        rs.nearPlane = protocol::fitClipRange(cam, s.sphereBounds()).nearPlane;
        rs.hiddenTypes = fs.hiddenTypes;
        const view::Image want = reference::renderReference(s, cam, kWidth, kHeight, rs).image;
        const test::ImageDiff d = test::compareImages(warm.read(), want, 3, kWidth * kHeight / 200, std::string("hidden-") + what);
        EXPECT_LE(d.differing, static_cast<std::uint64_t>(kWidth * kHeight / 200)) << "largest difference " << d.largest;
        return want;
    };
    const view::Image all = check("none hidden");
    fs.hiddenTypes[0] = 1u;  // type 0, the near layer
    const gl::FrameStats hidden = warm.render(scene, cam, kWidth, kHeight, fs);
    const view::Image behind = check("type 0 hidden");
    EXPECT_GT(test::compareImages(behind, all, 10, 0, "").differing, static_cast<std::uint64_t>(kWidth * kHeight / 50)) << "the far layer shows";
    std::size_t shownHidden = 0;
    for (std::uint32_t id : warm.readIds()) shownHidden += id != 0 && scene.particles().typeOf(id - 1) == 0;
    EXPECT_EQ(shownHidden, 0u) << "pixels showing a hidden type's glyph";
    if (!test::cpuEngine()) {
        EXPECT_GT(hidden.glyphsDrawn(), 0u);
    }
    warm.render(scene, cam, kWidth, kHeight, fs);
    check("type 0 hidden, again");
    fs.hiddenTypes[0] = 0u;
    warm.render(scene, cam, kWidth, kHeight, fs);
    check("shown again");
}

TEST(ColourMaps, NamesAndEndsAndNaN) {
    for (view::ColourMap m : {view::ColourMap::Viridis, view::ColourMap::Coolwarm, view::ColourMap::Categorical})
        EXPECT_EQ(view::parseColourMap(view::colourMapName(m)), m);
    EXPECT_FALSE(view::parseColourMap("jet"));
    EXPECT_EQ(view::colourOf(view::ColourMap::Viridis, std::nan(""), 0, 1), glm::dvec3(0.5));
    EXPECT_EQ(view::colourOf(view::ColourMap::Coolwarm, -5, 0, 1), view::colourOf(view::ColourMap::Coolwarm, 0, 0, 1)) << "clamped";
    EXPECT_NEAR(view::colourOf(view::ColourMap::Coolwarm, 0.5, 0, 1).g, 0.865, 1e-12) << "grey in the middle";
    EXPECT_EQ(view::colourOf(view::ColourMap::Categorical, 3.7, 0, 1), view::colourOf(view::ColourMap::Categorical, 13.0, 0, 1)) << "integer part, mod 10";
    EXPECT_EQ(view::colourOf(view::ColourMap::Categorical, -1.0, 0, 1), view::colourOf(view::ColourMap::Categorical, 9.0, 0, 1));
}

} // namespace
} // namespace glyphcast
