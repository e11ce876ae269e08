// How the types are drawn (FrameSettings::look): a global radius scale, covalent radii for
// element types, per-type colours and radii, against the CPU reference with the same look; a
// look that grows spheres past the radii their boxes were fitted to keeps the culling exact (the
// boxes grow too), under a warm view whose look changes.

#include "renderer/data/Elements.h"
#include "renderer/data/Synthetic.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/reference/CpuRaycaster.h"
#include "tests/support/GlSuite.h"
#include "tests/support/TestSupport.h"

#include <boost/json.hpp>
#include <gtest/gtest.h>

#include <random>

namespace glyphcast {
namespace {

const glm::vec3 kBackground(0.08f, 0.09f, 0.11f);
constexpr int kWidth = 256, kHeight = 192;

class LookGL : public test::GlSuite {};

// 800 atoms of three elements in a box, radii by type (van der Waals, as a PDB loads).
data::ParticleSet atoms() {
    std::mt19937 rng(21);
    std::uniform_real_distribution<float> u(-9.0f, 9.0f);
    data::ParticleSet s;
    s.types.clear();
    for (std::string_view e : {"C", "O", "H"}) s.types.push_back(data::typeForElementName(e, s.types.size(), 1.0f));
    for (int i = 0; i < 800; ++i) {
        s.positions.emplace_back(u(rng), u(rng), u(rng));
        s.typeIds.push_back(static_cast<std::uint8_t>(i % 3));
    }
    return s;
}

void expectReference(gl::FrameRenderer& r, const data::ParticleSet& s, const protocol::Camera& cam, const protocol::TypeLook& look, const std::string& what) {
    SCOPED_TRACE(what);
    reference::ReferenceSettings rs;
    rs.background = glm::dvec3(kBackground);
    rs.nearPlane = r.view().nearPlane;
    rs.look = look;
    const view::Image want = reference::renderReference(s, cam, kWidth, kHeight, rs).image;
    const test::ImageDiff d = test::compareImages(r.read(), want, 3, kWidth * kHeight / 200, "look-" + what);
    EXPECT_LE(d.differing, static_cast<std::uint64_t>(kWidth * kHeight / 200)) << "largest difference " << d.largest;
}

TEST_F(LookGL, ScaledCovalentAndStyledTypesEqualTheReference) {
    const data::ParticleSet s = atoms();
    gl::Scene scene{data::ParticleSet(s)};
    const protocol::Camera cam = test::lookAt({14, 10, 26}, {0, 0, 0}, 40);
    protocol::TypeLook scaled, covalent, styled;
    scaled.radiusScale = 0.6;
    covalent.radii = protocol::RadiusSet::Covalent;
    styled.styles = {{"O", std::array<std::uint8_t, 3>{30, 220, 40}, std::nullopt}, {"H", std::nullopt, 2.5}, {"Xx", std::nullopt, 9.0}};
    std::vector<std::uint64_t> lit;
    for (const auto& [name, look] : {std::pair{"plain", protocol::TypeLook{}}, std::pair{"scaled", scaled}, std::pair{"covalent", covalent}, std::pair{"styled", styled}}) {
        gl::FrameSettings fs;
        fs.background = kBackground;
        fs.look = look;
        gl::FrameRenderer r(test::testEngine());
        r.render(scene, cam, kWidth, kHeight, fs);
        expectReference(r, s, cam, look, name);
        std::uint64_t n = 0;
        for (std::uint32_t id : r.readIds()) n += id != 0;
        lit.push_back(n);
    }
    EXPECT_LT(lit[1], lit[0] * 9 / 10) << "smaller spheres cover less";
    EXPECT_LT(lit[2], lit[0] * 9 / 10) << "covalent radii are smaller than van der Waals";
    const auto covalentTypes = data::restyledTypes(s.types, covalent);
    EXPECT_NEAR(covalentTypes[0].radius, 0.76f, 1e-5f) << "carbon";
    EXPECT_NEAR(data::restyledTypes(s.types, styled)[2].radius, 2.5f, 1e-6f);
}

// A scale changing under a warm view on an orbit (up, then down): the culled frames equal
// "none"'s pixel for pixel (but equal-depth ties). A uniform scale grows the spheres in front
// as much as those behind, so this passes even with boxes that do not grow (tried); the test
// that needs the boxes to grow is ATypeGrownThroughTheLayerInFrontOfItStaysDrawn below.
TEST_F(LookGL, GrownSpheresKeepTheCullingExact) {
    data::ParticleSet sparse = data::generateSynthetic({"fcc", 20000, 6, 1.0});
    for (data::ParticleType& t : sparse.types) t.radius *= 0.5f;
    gl::Scene scene(std::move(sparse));
    // Close in, so cells just off screen hold spheres that grow into view, and sparse (a
    // spacing of 3 radii), so that grown spheres poke out past the boxes of those before them.
    const protocol::Camera start = protocol::dolly(protocol::namedView(protocol::ViewName::Iso, scene.bounds(), double(kWidth) / kHeight), 0.45);
    // The test engine against the GL path's unculled picture: on the CPU renderer, its grown boxes.
    gl::FrameRenderer culled(test::testEngine()), none;
    gl::FrameSettings s, n;
    n.culling = protocol::CullingMode::None;
    for (int f = 0; f < 8; ++f) {
        const double scale = f < 2 ? 1.0 : f < 5 ? 2.6 : 0.5;
        s.look.radiusScale = n.look.radiusScale = scale;
        const protocol::Camera cam = protocol::orbit(start, glm::radians(2.0 * f), 0.0);
        const gl::FrameStats st = culled.render(scene, cam, kWidth, kHeight, s);
        none.render(scene, cam, kWidth, kHeight, n);
        SCOPED_TRACE(testing::Message() << "frame " << f << ", scale " << scale);
        // The CPU renderer against the GL path: shading's rounding and silhouettes' aside.
        const int tolerance = test::cpuEngine() ? 3 : 0;
        const auto budget = static_cast<std::uint64_t>(kWidth * kHeight / (test::cpuEngine() ? 400 : 2000));
        EXPECT_LE(test::compareImages(culled.read(), none.read(), tolerance, budget, "look-grown").differing, budget);
        if (f == 4 && !test::cpuEngine()) {
            EXPECT_GT(st.culledByHzb, 0u) << "the culling still culls";
        }
    }
}

// A closed layer of small atoms (a) over a layer of smaller ones (b) 2 behind it; b's radius
// styled to 3 brings its spheres out in front of a's: their boxes, fitted to 0.3, must grow for
// the culling to keep them.
TEST_F(LookGL, ATypeGrownThroughTheLayerInFrontOfItStaysDrawn) {
    data::ParticleSet s;
    s.types = {{"a", 0.55f, {200, 80, 60, 255}}, {"b", 0.3f, {60, 120, 220, 255}}};
    for (int layer = 0; layer < 2; ++layer)
        for (int i = -15; i <= 15; ++i)
            for (int j = -15; j <= 15; ++j) {
                s.positions.emplace_back(float(i) + 0.5f * layer, float(j) + 0.5f * layer, layer == 0 ? 0.0f : -2.0f);
                s.typeIds.push_back(static_cast<std::uint8_t>(layer));
            }
    gl::Scene scene(data::ParticleSet(s), {8, 8, 2});
    const protocol::Camera cam = test::lookAt({3, 4, 24}, {0, 0, 0}, 40);
    gl::FrameSettings styled, none;
    styled.look.styles = {{"b", std::nullopt, 3.0}};
    none = styled;
    none.culling = protocol::CullingMode::None;
    gl::FrameRenderer culled(test::testEngine()), reference;
    gl::FrameSettings plain;
    culled.render(scene, cam, kWidth, kHeight, plain);  // warm, with b hidden behind a
    culled.render(scene, cam, kWidth, kHeight, plain);
    for (int f = 0; f < 2; ++f) {
        culled.render(scene, cam, kWidth, kHeight, styled);
        reference.render(scene, cam, kWidth, kHeight, none);
        const int tolerance = test::cpuEngine() ? 3 : 0;
        const auto budget = static_cast<std::uint64_t>(kWidth * kHeight / (test::cpuEngine() ? 400 : 2000));
        EXPECT_LE(test::compareImages(culled.read(), reference.read(), tolerance, budget, "look-layers").differing, budget) << "frame " << f;
    }
    std::uint64_t shownB = 0;
    for (std::uint32_t id : culled.readIds()) shownB += id != 0 && scene.particles().typeOf(id - 1) == 1;
    EXPECT_GT(shownB, static_cast<std::uint64_t>(kWidth * kHeight / 20)) << "b comes out in front of a";
}

TEST(TypeLook, JsonRoundTripsAndRefusals) {
    protocol::TypeLook look;
    look.radiusScale = 1.5;
    look.radii = protocol::RadiusSet::Covalent;
    look.styles = {{"O", std::array<std::uint8_t, 3>{255, 16, 0}, 1.25}};
    const auto back = protocol::readTypeLook(boost::json::parse(protocol::typeLookToJson(look)));
    ASSERT_TRUE(std::holds_alternative<protocol::TypeLook>(back)) << std::get<std::string>(back);
    EXPECT_EQ(std::get<protocol::TypeLook>(back), look);
    EXPECT_TRUE(std::get<protocol::TypeLook>(protocol::readTypeLook(boost::json::parse("null"))).plain());
    for (const char* bad : {R"({"radiusScale": 0})", R"({"radiusScale": 500})", R"({"radii": "vdw"})", R"({"styles": [{"colour": "#ffffff"}]})",
                            R"({"styles": [{"name": "O", "colour": "red"}]})", R"({"styles": [{"name": "O", "radius": -1}]})",
                            R"({"styles": [{"name": "O"}, {"name": "O"}]})", R"({"shine": 1})"}) {
        const auto r = protocol::readTypeLook(boost::json::parse(bad));
        ASSERT_TRUE(std::holds_alternative<std::string>(r)) << bad;
        EXPECT_NE(std::get<std::string>(r).find("look"), std::string::npos) << std::get<std::string>(r);
    }
}

} // namespace
} // namespace glyphcast
