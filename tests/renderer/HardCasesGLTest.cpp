// Numerically hard cases (issue 6, section 3) on llvmpipe against the double-precision CPU
// reference: huge coordinates, radii over eight orders of magnitude, near/far ratios of 1e7,
// grazing rays, degenerate cameras, NaN particles.

#include "renderer/reference/ImageMetrics.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/data/Synthetic.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/reference/CpuRaycaster.h"
#include "tests/support/GlSuite.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <random>

namespace glyphcast {
namespace {

using test::lookAt;

const glm::vec3 kBackground(0.08f, 0.09f, 0.11f);

class HardCasesGL : public test::GlSuite {
protected:
    static view::Image render(const data::ParticleSet& set, const protocol::Camera& camera, int w, int h, protocol::CullingMode culling = protocol::CullingMode::None, double nearPlane = 0) {
        gl::Scene scene{data::ParticleSet(set)};
        gl::FrameSettings s;
        s.culling = culling;
        s.nearPlane = nearPlane;
        s.background = kBackground;
        renderer->render(scene, camera, w, h, s);
        if (culling != protocol::CullingMode::None) renderer->render(scene, camera, w, h, s);  // with last frame's owners
        return renderer->read(true);
    }

    static view::Image reference(const data::ParticleSet& set, const protocol::Camera& camera, int w, int h, double nearPlane = 0) {
        reference::ReferenceSettings s;
        s.background = glm::dvec3(kBackground);
        s.nearPlane = nearPlane > 0 ? nearPlane : protocol::fitClipRange(camera, set.sphereBounds()).nearPlane;
        return reference::renderReference(set, camera, w, h, s).image;
    }
};

bool allFinite(const view::Image& img) {
    for (float d : img.viewDepth)
        if (std::isnan(d)) return false;
    return true;
}

// A cluster of 300 spheres of radius 0.7 in a 10-unit box, seen from 30 units away.
data::ParticleSet cluster() {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-5.0f, 5.0f);
    data::ParticleSet s;
    for (int i = 0; i < 300; ++i) s.positions.emplace_back(u(rng), u(rng), u(rng));
    s.types = {{"a", 0.7f, {180, 170, 90, 255}}};
    return s;
}

// World coordinates stored straight in float32 (a set whose origin is (0, 0, 0), as from a file
// format that holds floats): the renderer subtracts the eye in double, but the positions
// themselves are rounded to D * 2^-24 at an offset D. The image holds while that rounding stays
// well below a pixel; this test finds where it stops. (Sets with an origin: the next test.)
TEST_F(HardCasesGL, OffsetsFromTheOriginHoldUntilFloatRoundingReachesAPixel) {
    const data::ParticleSet base = cluster();
    const protocol::Camera cam = lookAt({3, 4, 30}, {0, 0, 0});
    const int w = 200, h = 200;
    const view::Image atOrigin = render(base, cam, w, h);
    std::printf("offset      pixels off by > 4/255   float rounding of a position\n");
    double lastHeld = 0;
    for (double offset : {1e3, 1e4, 1e5, 1e6, 1e7}) {
        data::ParticleSet moved = base;
        for (glm::vec3& p : moved.positions) p = glm::vec3(glm::dvec3(p) + glm::dvec3(offset));
        protocol::Camera c = cam;
        c.eye += glm::dvec3(offset);
        c.target += glm::dvec3(offset);
        const view::Image img = render(moved, c, w, h);
        ASSERT_TRUE(allFinite(img)) << "NaN depth at offset " << offset;
        const test::ImageDiff d = test::compareImages(img, atOrigin, 4, w * h, "");
        const double share = static_cast<double>(d.differing) / (w * h);
        std::printf("%8.0e    %6.2f%%                 %.2g units (radius 0.7)\n", offset, 100.0 * share, offset * std::ldexp(1.0, -24));
        if (share <= 0.005) lastHeld = offset;
        // At any offset the picture is still the cluster: covered where it was.
        const std::uint64_t covered = test::coveredPixels(img, reference(data::ParticleSet{}, c, w, h));
        EXPECT_GT(covered, static_cast<std::uint64_t>(w * h / 20)) << "offset " << offset;
    }
    std::printf("the image holds (<= 0.5%% of pixels off) up to an offset of %.0e\n", lastHeld);
    EXPECT_GE(lastHeld, 1e4);  // float32 positions: 1e4 rounds by 6e-4 units, far below a pixel here
}

// The same scene with its offset held in the set's double origin (as the LAMMPS loader does
// for a box far from (0, 0, 0)): the image is the one at the origin up to 1e7 and beyond.
TEST_F(HardCasesGL, OffsetsHeldInTheSetsOriginKeepTheImageAt1e7) {
    const data::ParticleSet base = cluster();
    const protocol::Camera cam = lookAt({3, 4, 30}, {0, 0, 0});
    const int w = 200, h = 200;
    const view::Image atOrigin = render(base, cam, w, h);
    for (double offset : {1e5, 1e7, 1e9}) {
        data::ParticleSet moved = base;
        moved.origin = glm::dvec3(offset, -offset, offset);
        protocol::Camera c = cam;
        c.eye += moved.origin;
        c.target += moved.origin;
        for (protocol::CullingMode m : {protocol::CullingMode::None, protocol::CullingMode::Both}) {
            const view::Image img = render(moved, c, w, h, m);
            const test::ImageDiff d = test::compareImages(img, atOrigin, 1, 0, "");
            EXPECT_EQ(d.differing, 0u) << "offset " << offset << ", culling " << protocol::cullingModeName(m);
        }
        EXPECT_EQ(moved.sphereBounds().centre(), base.sphereBounds().centre() + moved.origin);  // world bounds
    }
}

TEST_F(HardCasesGL, ALammpsBoxFarFromTheOriginLoadsRelativeToItsCentre) {
    // The same atoms in a box at 0 and in a box at 1e7: the loader keeps the far one's
    // positions relative to its box centre, and both render alike.
    auto dump = [](double shift) {
        std::string text = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n300\nITEM: BOX BOUNDS pp pp pp\n";
        char line[128];
        for (int k = 0; k < 3; ++k) {
            std::snprintf(line, sizeof line, "%.3f %.3f\n", shift - 6.0, shift + 6.0);
            text += line;
        }
        text += "ITEM: ATOMS id type x y z\n";
        const data::ParticleSet c = cluster();
        for (std::size_t i = 0; i < c.size(); ++i) {
            std::snprintf(line, sizeof line, "%zu 1 %.6f %.6f %.6f\n", i + 1, shift + c.positions[i].x, shift + c.positions[i].y, shift + c.positions[i].z);
            text += line;
        }
        const std::string path = (test::outputDir() / ("far-box-" + std::to_string(static_cast<long long>(shift)) + ".lammpstrj")).string();
        std::ofstream(path) << text;
        auto source = data::openSource(path);
        EXPECT_TRUE(std::holds_alternative<std::unique_ptr<data::ParticleSource>>(source));
        data::LoadOptions options;
        options.radius = 0.7f;
        auto loaded = data::loadFrame(*std::get<std::unique_ptr<data::ParticleSource>>(source), 0, options);
        EXPECT_TRUE(std::holds_alternative<data::ParticleSet>(loaded));
        return std::get<data::ParticleSet>(std::move(loaded));
    };
    const data::ParticleSet near = dump(0.0), far = dump(1e7);
    EXPECT_EQ(near.origin, glm::dvec3(0.0));
    EXPECT_EQ(far.origin, glm::dvec3(1e7));
    EXPECT_NEAR(far.positions[0].x, near.positions[0].x, 1e-5);  // relative, at full float precision
    const protocol::Camera cam = lookAt({3, 4, 30}, {0, 0, 0});
    protocol::Camera farCam = cam;
    farCam.eye += glm::dvec3(1e7);
    farCam.target += glm::dvec3(1e7);
    const test::ImageDiff d = test::compareImages(render(far, farCam, 200, 200), render(near, cam, 200, 200), 4, 40, "far-lammps-box");
    EXPECT_LE(d.differing, 40u);
}

TEST_F(HardCasesGL, AnXyzFileFarFromTheOriginLoadsRelativeToItsFirstAtom) {
    const data::ParticleSet c = cluster();
    std::string text = std::to_string(c.size()) + "\nfar away\n";
    char line[128];
    for (std::size_t i = 0; i < c.size(); ++i) {
        std::snprintf(line, sizeof line, "C %.6f %.6f %.6f\n", 5e6 + c.positions[i].x, c.positions[i].y, -5e6 + c.positions[i].z);
        text += line;
    }
    const std::string path = (test::outputDir() / "far.xyz").string();
    std::ofstream(path) << text;
    auto source = data::openSource(path);
    ASSERT_TRUE(std::holds_alternative<std::unique_ptr<data::ParticleSource>>(source));
    auto loaded = data::loadFrame(*std::get<std::unique_ptr<data::ParticleSource>>(source), 0, data::LoadOptions{});
    ASSERT_TRUE(std::holds_alternative<data::ParticleSet>(loaded));
    const data::ParticleSet& far = std::get<data::ParticleSet>(loaded);
    EXPECT_EQ(far.origin, glm::dvec3(std::round(5e6 + c.positions[0].x), std::round(c.positions[0].y), std::round(-5e6 + c.positions[0].z)));
    for (std::size_t i = 0; i < c.size(); ++i) {
        const glm::dvec3 world = far.origin + glm::dvec3(far.positions[i]);
        ASSERT_NEAR(world.x, 5e6 + c.positions[i].x, 1e-5) << i;
        ASSERT_NEAR(world.z, -5e6 + c.positions[i].z, 1e-5) << i;
    }
}

TEST_F(HardCasesGL, RadiiOverEightOrdersOfMagnitudeMatchTheReference) {
    // Log-uniform radii from 5e-6 to 0.05 of the scene size (100 units), one in fifty up to 0.3:
    // sub-pixel splats to spheres spanning much of the view.
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-50.0f, 50.0f), e(-4.0f, 0.0f);
    data::ParticleSet s;
    for (int i = 0; i < 300; ++i) {
        s.positions.emplace_back(u(rng), u(rng), u(rng));
        s.radii.push_back(std::pow(10.0f, e(rng)) * 100.0f * (i % 50 == 0 ? 0.3f : 0.05f));
        s.colours.emplace_back(static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()), 255);
    }
    const int w = 256, h = 256;
    const protocol::Camera cam = protocol::namedView(protocol::ViewName::Iso, s.sphereBounds(), 1.0);
    for (protocol::CullingMode m : {protocol::CullingMode::None, protocol::CullingMode::Both}) {
        const view::Image img = render(s, cam, w, h, m);
        const test::ImageDiff d = test::compareImages(img, reference(s, cam, w, h), 3, w * h / 200, std::string("radii-") + std::string(protocol::cullingModeName(m)));
        EXPECT_LE(d.differing, static_cast<std::uint64_t>(w * h / 200)) << protocol::cullingModeName(m) << ": largest " << d.largest;
    }
    // And a sphere 1e4 times the scene's size around the camera: the inside of it, everywhere.
    data::ParticleSet huge = s;
    huge.positions.emplace_back(0.0f, 0.0f, 0.0f);
    huge.radii.push_back(1e6f);
    huge.colours.emplace_back(40, 200, 90, 255);
    const view::Image inside = render(huge, cam, w, h, protocol::CullingMode::Both, 0.01);
    ASSERT_TRUE(allFinite(inside));
    for (std::size_t i = 0; i < inside.viewDepth.size(); ++i) ASSERT_TRUE(std::isfinite(inside.viewDepth[i])) << "pixel " << i << " sees nothing";
}

TEST_F(HardCasesGL, DepthOrderHoldsAtANearFarRatioOf1e7) {
    // A small sphere 1 unit from the eye sets the near plane; 1e7 units away a red sphere hides
    // a blue one of the same size only 10 units (one part in a million) behind it. With the
    // reversed float depth the blue one must not show through anywhere.
    data::ParticleSet s;
    s.positions = {{0.0f, -0.2f, -1.0f}, {0.0f, 0.0f, -1e7f}, {0.0f, 0.0f, -10000010.0f}};
    s.radii = {0.01f, 4e5f, 4e5f};
    s.colours = {{200, 200, 200, 255}, {220, 60, 40, 255}, {40, 80, 220, 255}};
    const protocol::Camera cam = lookAt({0, 0, 0}, {0, 0, -1});
    const int w = 128, h = 128;
    const protocol::ClipRange clip = protocol::fitClipRange(cam, s.sphereBounds());
    EXPECT_LT(clip.nearPlane / clip.farPlane, 1e-6);
    const view::Image img = render(s, cam, w, h);
    std::uint64_t red = 0, blue = 0;
    for (std::size_t i = 0; i < img.rgba.size(); i += 4) {
        const bool covered = img.rgba[i] > 30 || img.rgba[i + 2] > 30;
        if (!covered) continue;
        (img.rgba[i] > img.rgba[i + 2] ? red : blue) += 1;
    }
    EXPECT_GT(red, 200u);  // about 10 px of radius
    EXPECT_EQ(blue, 0u) << "the farther sphere showed through";
    const test::ImageDiff d = test::compareImages(img, reference(s, cam, w, h), 3, 20, "near-far-1e7");
    EXPECT_LE(d.differing, 20u);
}

TEST_F(HardCasesGL, GrazingRaysLeaveNoHolesOrSpeckles) {
    // A row of touching spheres seen almost edge-on, and a large sphere whose silhouette crosses
    // many pixels at a grazing angle: every pixel the reference covers is covered, and colour
    // differences stay on silhouettes (no isolated wrong pixels inside a sphere).
    data::ParticleSet s;
    for (int i = 0; i < 40; ++i) s.positions.emplace_back(static_cast<float>(i) * 2.0f, 0.0f, 0.0f);
    s.positions.emplace_back(40.0f, 30.0f, -20.0f);
    s.radii.assign(40, 1.0f);
    s.radii.push_back(25.0f);
    s.colours.assign(41, {190, 150, 100, 255});
    const protocol::Camera cam = lookAt({-30, 6, 4}, {80, 0, 0}, 40.0);
    const int w = 320, h = 240;
    const view::Image img = render(s, cam, w, h, protocol::CullingMode::Both);
    const view::Image ref = reference(s, cam, w, h);
    std::uint64_t holes = 0, speckles = 0;
    for (int y = 1; y + 1 < h; ++y)
        for (int x = 1; x + 1 < w; ++x) {
            const bool refCovered = std::isfinite(ref.depth(x, y)), covered = std::isfinite(img.depth(x, y));
            // A hole: the reference covers the pixel and all 8 neighbours, the GL image does not.
            bool interior = refCovered;
            for (int dy = -1; dy <= 1 && interior; ++dy)
                for (int dx = -1; dx <= 1 && interior; ++dx) interior = std::isfinite(ref.depth(x + dx, y + dy));
            if (interior && !covered) ++holes;
            // A speckle: a pixel off by more than 8/255 whose 8 neighbours all match.
            auto off = [&](int px, int py) {
                const std::uint8_t* a = img.pixel(px, py);
                const std::uint8_t* b = ref.pixel(px, py);
                return std::max({std::abs(a[0] - b[0]), std::abs(a[1] - b[1]), std::abs(a[2] - b[2])}) > 8;
            };
            if (off(x, y)) {
                bool isolated = true;
                for (int dy = -1; dy <= 1 && isolated; ++dy)
                    for (int dx = -1; dx <= 1 && isolated; ++dx)
                        if ((dx || dy) && off(x + dx, y + dy)) isolated = false;
                speckles += isolated && interior;
            }
        }
    EXPECT_EQ(holes, 0u);
    EXPECT_EQ(speckles, 0u);
}

TEST_F(HardCasesGL, DegenerateCamerasAreRefusedNotRenderedAsNaN) {
    const data::ParticleSet s = cluster();
    gl::Scene scene{data::ParticleSet(s)};
    auto bad = [](glm::dvec3 eye, glm::dvec3 target, glm::dvec3 up, double fov) {
        protocol::Camera c;
        c.eye = eye;
        c.target = target;
        c.up = up;
        c.fovYDegrees = fov;
        return c;
    };
    const protocol::Camera cameras[] = {
        bad({0, 0, 30}, {0, 0, 0}, {0, 0, 1}, 30),   // up parallel to the view
        bad({0, 0, 30}, {0, 0, 0}, {0, 0, 0}, 30),   // zero up
        bad({0, 0, 30}, {0, 0, 30}, {0, 1, 0}, 30),  // eye == target
        bad({0, 0, 30}, {0, 0, 0}, {0, 1, 0}, 0),    // fov 0
        bad({0, 0, 30}, {0, 0, 0}, {0, 1, 0}, 180),  // fov 180
        bad({0, 0, std::numeric_limits<double>::quiet_NaN()}, {0, 0, 0}, {0, 1, 0}, 30),
    };
    for (const protocol::Camera& c : cameras) {
        ASSERT_TRUE(protocol::validateCamera(c)) << "accepted " << c.eye.z << " " << c.fovYDegrees;
        EXPECT_THROW(renderer->render(scene, c, 64, 64, gl::FrameSettings{}), std::invalid_argument) << *protocol::validateCamera(c);
    }
    // The renderer still works afterwards.
    const view::Image img = render(s, lookAt({3, 4, 30}, {0, 0, 0}), 64, 64);
    EXPECT_TRUE(allFinite(img));
}

TEST_F(HardCasesGL, NonFiniteParticlesAreSkippedAndCounted) {
    // Loaders drop them (tests/renderer/*Test.cpp); a set built in code is cleaned by the scene.
    data::ParticleSet s = cluster();
    const protocol::Camera cam = lookAt({3, 4, 30}, {0, 0, 0});
    const view::Image clean = render(s, cam, 128, 128);
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    s.positions.insert(s.positions.begin() + 10, {nan, 0.0f, 0.0f});
    s.positions.push_back({0.0f, inf, 0.0f});
    s.positions.push_back({1.0f, 2.0f, -inf});
    gl::Scene scene{data::ParticleSet(s)};
    EXPECT_EQ(scene.particles().size(), 300u);
    EXPECT_EQ(scene.particles().skippedNonFinite, 3u);
    gl::FrameSettings settings;
    settings.culling = protocol::CullingMode::None;
    settings.background = kBackground;
    renderer->render(scene, cam, 128, 128, settings);
    const view::Image img = renderer->read(true);
    EXPECT_TRUE(allFinite(img));
    EXPECT_TRUE(img.rgba == clean.rgba);
}

// Quantized positions (section 4): the GPU decodes exactly what the CPU does, and at default
// settings the picture is the float one but for silhouette pixels a few levels off.
TEST_F(HardCasesGL, QuantizedPositionsDecodeExactlyAndLookTheSame) {
    for (const char* kind : {"crack", "random"}) {
        const data::ParticleSet set = data::generateSynthetic({kind, 60000, 3, 2.0});
        gl::Scene floats{data::ParticleSet(set)};
        gl::Scene quantized{data::ParticleSet(set), {15, 15, 15}, data::PositionStorage::Quantized16};
        const protocol::Camera cam = protocol::namedView(protocol::ViewName::Iso, floats.bounds(), 4.0 / 3.0);
        gl::FrameSettings defaults;
        defaults.background = kBackground;
        renderer->render(floats, cam, 512, 384, defaults);
        renderer->render(floats, cam, 512, 384, defaults);
        const view::Image f = renderer->read(true);
        renderer->render(quantized, cam, 512, 384, defaults);
        renderer->render(quantized, cam, 512, 384, defaults);
        const view::Image q = renderer->read(true);
        const reference::ImageError e = reference::compareToReference(q, f);
        std::printf("[ quantized %s ] largest move %.3g radii, PSNR %.1f dB, %.3f%% of pixels differ, %.3f%% by more than 3/255, largest %d\n", kind,
                    quantized.quantization().largestErrorInRadii, e.psnr, 100 * e.differingShare, 100 * e.visibleShare, e.largest);
        EXPECT_LT(quantized.quantization().largestErrorInRadii, 1e-3) << kind;
        EXPECT_LE(e.visibleShare, 5e-4) << kind << ": at most 0.05% of pixels visibly off (more than 3/255)";
        EXPECT_GE(e.psnr, 50.0) << kind;

        // The same decoded floats as a float scene: bit-identical frames (the lattice is exact
        // in float on both sides), so what the CPU reference sees is what the GPU draws.
        data::ParticleSet decoded = quantized.particles();
        decoded.positions.resize(decoded.size());
        decoded.forEachPosition([&](std::size_t i, const glm::vec3& p) { decoded.positions[i] = p; });
        decoded.quantized = {};
        gl::Scene same{std::move(decoded)};
        gl::FrameSettings none;
        none.culling = protocol::CullingMode::None;
        none.background = kBackground;
        renderer->render(quantized, cam, 256, 192, none);
        const view::Image a = renderer->read(true);
        renderer->render(same, cam, 256, 192, none);
        const view::Image b = renderer->read(true);
        EXPECT_TRUE(a.viewDepth == b.viewDepth) << kind;
        EXPECT_TRUE(a.rgba == b.rgba) << kind;
    }
}

} // namespace
} // namespace glyphcast
