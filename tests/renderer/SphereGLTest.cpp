// GL tests: need an EGL context (Mesa llvmpipe is enough), no GPU.

#include "renderer/view/ShadingModel.h"
#include "renderer/view/ViewParams.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/ShaderProgram.h"
#include "renderer/reference/CpuRaycaster.h"
#include "renderer/reference/RaySphere.h"
#include "tests/support/GlSuite.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <random>

namespace glyphcast {
namespace {

using test::lookAt;

const glm::vec4 kBackground(0.08f, 0.09f, 0.11f, 1.0f);

class SphereGL : public test::GlSuite {
protected:
    // Renders `set` on the GPU with the near plane glyphcast-render would use, without culling
    // (the culling modes are compared against this in CullingGLTest).
    static view::Image render(const data::ParticleSet& set, const protocol::Camera& camera, int w, int h, float splat = 1.0f, double nearPlane = 0.0) {
        gl::Scene scene(set);
        gl::FrameSettings settings;
        settings.culling = protocol::CullingMode::None;
        settings.splatThresholdPx = splat;
        settings.nearPlane = nearPlane;
        settings.background = glm::vec3(kBackground);
        renderer->render(scene, camera, w, h, settings);
        return renderer->read(true);
    }

    static reference::ReferenceImage reference(const data::ParticleSet& set, const protocol::Camera& camera, int w, int h, double splat = 1.0, double nearPlane = 0.0) {
        reference::ReferenceSettings s;
        s.splatThresholdPx = splat;
        s.background = glm::dvec3(kBackground);
        s.nearPlane = nearPlane > 0 ? nearPlane : static_cast<float>(protocol::fitClipRange(camera, set.sphereBounds()).nearPlane);
        return reference::renderReference(set, camera, w, h, s);
    }
};

data::ParticleSet oneSphere(glm::vec3 centre, float radius, glm::u8vec4 colour = {200, 120, 60, 255}) {
    data::ParticleSet s;
    s.positions = {centre};
    s.types = {data::ParticleType{"s", radius, colour}};
    return s;
}

TEST_F(SphereGL, ContextIsOpenGL45) {
    EXPECT_NE(context->version().find("4.5"), std::string::npos) << context->version();
    EXPECT_FALSE(context->renderer().empty());
}

TEST_F(SphereGL, EveryEmbeddedShaderCompiles) {
    // Every program the renderer builds, so a broken shader names itself here.
    const std::vector<std::vector<std::string>> programs = {
        {"glyph.vert", "glyph.frag"}, {"fullscreen.vert", "shade.frag"}, {"cell_box.vert", "empty.frag"},
        {"cell_test.comp"}, {"cull.comp"}, {"cull_blocks.comp"}, {"hzb_build.comp"}, {"splats.comp"}, {"fullscreen.vert", "splat_resolve.frag"}, {"owners.comp"}, {"owner_bits.comp"}, {"occluders.comp"},
        {"fill.comp"}, {"owner_blocks.comp"}, {"recull.comp"}, {"recolour.comp"}, {"fullscreen.vert", "ao.frag"}, {"outline.vert", "outline.frag"},
        {"depth_tiles.comp"}, {"fullscreen.vert", "depth_take.frag"}};
    std::size_t stages = 0;
    for (const auto& files : programs) {
        EXPECT_NO_THROW(gl::buildProgram(files, view::shading::glslDefines())) << files.front();
        stages += files.size();
    }
    // fill.comp is also built from a glyph list (HoleFill).
    EXPECT_NO_THROW(gl::buildProgram({"fill.comp"}, view::shading::glslDefines() + "#define FILL_FROM_LIST 1\n")) << "fill.comp from a list";
    std::size_t shaderFiles = 0;
    for (const std::string& name : gl::embeddedShaderNames()) shaderFiles += name.ends_with(".glsl") ? 0 : 1;
    EXPECT_EQ(shaderFiles, 24u) << "a new shader file should join the list above";
    EXPECT_GE(stages, shaderFiles);
}

// One sphere against the analytic answer computed in double: every pixel whose coverage
// differs lies on the silhouette (a neighbour within one pixel has the other coverage), and
// the depth of every covered pixel is within 1e-5 of the exact one, relative.
TEST_F(SphereGL, OneSphereSilhouetteAndDepthMatchTheAnalyticOnes) {
    const int w = 256, h = 192;
    for (const glm::vec3 centre : {glm::vec3(0, 0, 0), glm::vec3(1.4f, 0.9f, -0.5f), glm::vec3(-1.8f, -0.2f, 0.3f)}) {
        SCOPED_TRACE(testing::Message() << "centre " << centre.x << "," << centre.y << "," << centre.z);
        const data::ParticleSet set = oneSphere(centre, 0.8f);
        const protocol::Camera cam = lookAt({0.2, 0.1, 6.0}, {0, 0, 0}, 40.0);
        const view::Image img = render(set, cam, w, h);
        const glm::dmat3 rot = protocol::viewRotation(cam);
        const glm::dvec3 c = rot * (glm::dvec3(centre) - cam.eye);
        const double tanHalf = std::tan(glm::radians(cam.fovYDegrees) / 2);
        std::vector<int> analytic(static_cast<std::size_t>(w * h));
        std::vector<double> exactDepth(analytic.size());
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const double nx = ((x + 0.5) / w * 2 - 1) * tanHalf * w / h;
                const double ny = ((h - 1 - y + 0.5) / h * 2 - 1) * tanHalf;
                const glm::dvec3 d = glm::normalize(glm::dvec3(nx, ny, -1));
                const auto hit = reference::intersectSphere(-c, d, 0.8);
                const std::size_t i = static_cast<std::size_t>(y * w + x);
                analytic[i] = hit ? 1 : 0;
                exactDepth[i] = hit ? hit->tNear * -d.z : 0.0;
            }
        int mismatches = 0, covered = 0;
        double worstDepth = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const std::size_t i = static_cast<std::size_t>(y * w + x);
                const bool gpu = std::isfinite(img.viewDepth[i]);
                if (gpu != (analytic[i] == 1)) {
                    ++mismatches;
                    bool nearEdge = false;
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx) {
                            const int xx = x + dx, yy = y + dy;
                            if (xx >= 0 && yy >= 0 && xx < w && yy < h && analytic[static_cast<std::size_t>(yy * w + xx)] != analytic[i]) nearEdge = true;
                        }
                    EXPECT_TRUE(nearEdge) << "pixel " << x << "," << y << " is off by more than one pixel from the silhouette";
                }
                if (gpu && analytic[i]) {
                    ++covered;
                    worstDepth = std::max(worstDepth, std::abs(img.viewDepth[i] - exactDepth[i]) / exactDepth[i]);
                }
            }
        EXPECT_GT(covered, 1000);
        EXPECT_LT(mismatches, covered / 50);
        EXPECT_LT(worstDepth, 1e-5);
    }
}

TEST_F(SphereGL, OverlappingSpheresOccludeInDepthOrder) {
    data::ParticleSet s;
    s.positions = {{0, 0, 0}, {0.9f, 0, -1.2f}, {-0.6f, 0.2f, 0.4f}};
    s.types = {{"red", 1.0f, {220, 30, 30, 255}}, {"blue", 1.0f, {30, 30, 220, 255}}, {"green", 0.5f, {30, 220, 30, 255}}};
    s.typeIds = {0, 1, 2};
    const protocol::Camera cam = lookAt({0, 0, 8}, {0, 0, 0});
    const int w = 200, h = 200;
    const view::Image img = render(s, cam, w, h);
    const reference::ReferenceImage ref = reference(s, cam, w, h);
    // Where the reference sees sphere k, the GPU pixel has sphere k's hue.
    std::uint64_t checked = 0, wrong = 0;
    for (std::size_t i = 0; i < ref.ids.size(); ++i) {
        if (ref.ids[i] < 0) continue;
        const std::uint8_t* p = &img.rgba[4 * i];
        const int dominant = p[0] > p[1] && p[0] > p[2] ? 0 : p[2] > p[1] ? 1 : 2;
        ++checked;
        wrong += dominant != ref.ids[i] ? 1 : 0;
    }
    EXPECT_GT(checked, 5000u);
    EXPECT_LE(wrong, checked / 200) << "pixels showing the wrong sphere";  // only along intersection curves
    const test::ImageDiff d = test::compareImages(img, ref.image, 3, 40, "occlusion");
    EXPECT_LE(d.differing, 40u);
}

// A small random scene of mixed sizes (ray cast and splatted glyphs, per-particle colours
// and radii) matches the CPU reference: at most 0.5% of pixels may differ by more than 3/255
// in a channel (silhouettes, where float and double disagree on a pixel centre).
TEST_F(SphereGL, SmallSceneMatchesTheCpuReference) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-10.0f, 10.0f), r(0.05f, 1.2f);
    data::ParticleSet s;
    for (int i = 0; i < 400; ++i) {
        s.positions.emplace_back(u(rng), u(rng), u(rng));
        s.radii.push_back(i % 10 == 0 ? 0.02f : r(rng));  // every tenth one is a splat
        s.colours.emplace_back(static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()), 255);
    }
    const int w = 320, h = 240;
    for (protocol::ViewName v : {protocol::ViewName::Front, protocol::ViewName::Iso}) {
        const protocol::Camera cam = protocol::namedView(v, s.sphereBounds(), double(w) / h);
        const view::Image img = render(s, cam, w, h);
        const reference::ReferenceImage ref = reference(s, cam, w, h);
        const test::ImageDiff d = test::compareImages(img, ref.image, 3, w * h / 200, std::string("scene-") + std::string(protocol::viewNameString(v)));
        EXPECT_LE(d.differing, static_cast<std::uint64_t>(w * h / 200)) << protocol::viewNameString(v) << ": largest difference " << d.largest;
        EXPECT_GT(test::coveredPixels(img, reference(data::ParticleSet{}, cam, w, h).image), static_cast<std::uint64_t>(w * h / 10));
    }
}

// A pick reads the glyph id at a pixel; the scene's keys turn it into the file's id. Over every
// pixel inside a sphere of the reference (its 5 x 5 neighbourhood the same sphere, so no
// silhouette is asked about), the culled frame's id names the reference's particle. Then the
// highlight: only that sphere's pixels and a ring two pixels wide around it change.
TEST_F(SphereGL, APickNamesTheParticleTheReferenceShowsAndTheHighlightRingsIt) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-10.0f, 10.0f), r(0.8f, 2.0f);
    data::ParticleSet s;
    for (int i = 0; i < 300; ++i) {
        s.positions.emplace_back(u(rng), u(rng), u(rng));
        s.radii.push_back(r(rng));
        s.keys.push_back(static_cast<std::uint32_t>(1000 + 7 * i));  // ids in the file's order, not the grid's
    }
    s.keysAreIds = true;
    const int w = 240, h = 180;
    const protocol::Camera cam = protocol::namedView(protocol::ViewName::Iso, s.sphereBounds(), double(w) / h);
    const reference::ReferenceImage ref = reference(s, cam, w, h);
    gl::Scene scene{data::ParticleSet(s)};
    ASSERT_TRUE(scene.keys() && scene.keys()->ids);
    gl::FrameSettings settings;
    settings.background = glm::vec3(kBackground);
    renderer->render(scene, cam, w, h, settings);
    const view::Image plain = renderer->read();
    auto refId = [&](int x, int y) { return ref.ids[static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x)]; };
    std::size_t asked = 0, wrong = 0;
    std::uint32_t picked = 0;
    for (int y = 2; y < h - 2; ++y)
        for (int x = 2; x < w - 2; ++x) {
            const std::int64_t want = refId(x, y);
            bool inside = want >= 0;
            for (int dy = -2; dy <= 2 && inside; ++dy)
                for (int dx = -2; dx <= 2 && inside; ++dx) inside = refId(x + dx, y + dy) == want;
            if (!inside) continue;
            ++asked;
            const std::uint32_t id = renderer->idAt(x, y);
            if (id == 0 || scene.keys()->keyOf[id - 1] != s.keys[static_cast<std::size_t>(want)]) ++wrong;
            if (!picked && asked > 500) picked = id;
        }
    EXPECT_GT(asked, static_cast<std::size_t>(w * h / 20));
    EXPECT_EQ(wrong, 0u) << "of " << asked << " pixels inside spheres";
    EXPECT_EQ(renderer->idAt(-1, 0), 0u);
    EXPECT_EQ(renderer->idAt(w, 0), 0u);

    ASSERT_NE(picked, 0u);
    settings.highlight = {picked, 0};
    renderer->render(scene, cam, w, h, settings);
    const view::Image lit = renderer->read();
    const std::vector<std::uint32_t> ids = renderer->readIds();
    std::size_t own = 0, ownChanged = 0, farChanged = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
            const bool changed = std::memcmp(&lit.rgba[4 * i], &plain.rgba[4 * i], 4) != 0;
            if (ids[i] == picked) {
                ++own;
                ownChanged += changed;
                continue;
            }
            bool near = false;
            for (int dy = -2; dy <= 2; ++dy)
                for (int dx = -2; dx <= 2; ++dx) {
                    const int qx = x + dx, qy = y + dy;
                    near = near || (qx >= 0 && qy >= 0 && qx < w && qy < h && ids[static_cast<std::size_t>(qy) * w + static_cast<std::size_t>(qx)] == picked);
                }
            farChanged += changed && !near;
        }
    EXPECT_GT(own, 0u);
    EXPECT_EQ(ownChanged, own) << "the picked sphere is tinted";
    EXPECT_EQ(farChanged, 0u) << "nothing beyond the ring changes";
}

TEST_F(SphereGL, SubPixelGlyphsBecomeOneFlatSplatEach) {
    if (test::cpuEngine()) GTEST_SKIP() << "splats are the GL path's: the CPU renderer ray casts every glyph";
    data::ParticleSet s;
    for (int i = 0; i < 50; ++i) s.positions.emplace_back(static_cast<float>(i % 10) * 10.0f, static_cast<float>(i / 10) * 10.0f, 0.0f);
    s.types = {{"dust", 0.01f, {100, 150, 200, 255}}};
    const protocol::Camera cam = lookAt({45, 20, 300}, {45, 20, 0});
    const view::Image img = render(s, cam, 256, 256);
    const reference::ReferenceImage ref = reference(s, cam, 256, 256);
    EXPECT_EQ(test::coveredPixels(img, reference(data::ParticleSet{}, cam, 256, 256).image), 50u);
    const test::ImageDiff d = test::compareImages(img, ref.image, 1, 0, "splats");
    EXPECT_EQ(d.differing, 0u);
}

TEST_F(SphereGL, SceneFarFromTheOriginLooksTheSame) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-5.0f, 5.0f);
    data::ParticleSet base;
    for (int i = 0; i < 200; ++i) base.positions.emplace_back(u(rng), u(rng), u(rng));
    base.types = {{"a", 0.7f, {180, 180, 90, 255}}};
    const protocol::Camera cam = lookAt({3, 4, 30}, {0, 0, 0});
    const view::Image atOrigin = render(base, cam, 200, 200);
    for (double offset : {1e3, 1e4}) {
        data::ParticleSet moved = base;
        for (glm::vec3& p : moved.positions) p += glm::vec3(static_cast<float>(offset));
        protocol::Camera c = cam;
        c.eye += glm::dvec3(offset);
        c.target += glm::dvec3(offset);
        const view::Image img = render(moved, c, 200, 200);
        // Moving to 1e4 rounds positions to 1e-3 (float32): a few silhouette pixels may change.
        const test::ImageDiff d = test::compareImages(img, atOrigin, 4, 200, "offset-" + std::to_string(static_cast<int>(offset)));
        EXPECT_LE(d.differing, 200u) << "offset " << offset;
    }
}

TEST_F(SphereGL, CameraInsideASphereSeesItsInsideAndNoNaN) {
    const data::ParticleSet s = oneSphere({0, 0, 0}, 5.0f);
    const protocol::Camera cam = lookAt({0.5, 0.2, 1.0}, {0, 0, -1});
    const view::Image img = render(s, cam, 64, 64, 1.0f, 0.01);
    for (std::size_t i = 0; i < img.viewDepth.size(); ++i) {
        ASSERT_TRUE(std::isfinite(img.viewDepth[i])) << "pixel " << i << " is not covered";
        ASSERT_GT(img.viewDepth[i], 0.0f);
    }
    const reference::ReferenceImage ref = reference(s, cam, 64, 64, 1.0, 0.01);
    EXPECT_LE(test::compareImages(img, ref.image, 3, 8, "inside").differing, 8u);
}

} // namespace
} // namespace glyphcast
