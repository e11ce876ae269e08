// Ambient occlusion (docs/RENDERING.md "Ambient occlusion"): the screen-space estimate against
// the CPU reference's, found by sampling rays from every pixel's point against every sphere; it
// darkens a packing's crevices, moves the picture towards the reference's, changes nothing the
// culling does, and stays exact under every culling mode.

#include "renderer/data/Synthetic.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/reference/CpuRaycaster.h"
#include "renderer/reference/ImageMetrics.h"
#include "tests/support/GlSuite.h"
#include "tests/support/TestSupport.h"

#include <glm/trigonometric.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace glyphcast {
namespace {

constexpr int kWidth = 256, kHeight = 192;
const glm::vec3 kBackground(0.08f, 0.09f, 0.11f);

class AoGL : public test::GlSuite {};

double meanLuma(const view::Image& image) {
    double sum = 0;
    for (std::size_t i = 0; i < image.rgba.size(); i += 4) sum += 0.299 * image.rgba[i] + 0.587 * image.rgba[i + 1] + 0.114 * image.rgba[i + 2];
    return sum / static_cast<double>(image.rgba.size() / 4);
}

// Mean absolute luma difference.
double lumaError(const view::Image& a, const view::Image& b) {
    double sum = 0;
    for (std::size_t i = 0; i < a.rgba.size(); i += 4)
        sum += std::abs((0.299 * a.rgba[i] + 0.587 * a.rgba[i + 1] + 0.114 * a.rgba[i + 2]) - (0.299 * b.rgba[i] + 0.587 * b.rgba[i + 1] + 0.114 * b.rgba[i + 2]));
    return sum / static_cast<double>(a.rgba.size() / 4);
}

TEST_F(AoGL, ScreenSpaceOcclusionDarkensCrevicesTowardsTheSampledReference) {
    const data::ParticleSet s = data::generateSynthetic({"fcc", 6000, 3, 1.0});
    gl::Scene scene{data::ParticleSet(s)};
    const protocol::Camera cam = protocol::namedView(protocol::ViewName::Iso, scene.bounds(), double(kWidth) / kHeight);
    reference::ReferenceSettings rs;
    rs.background = glm::dvec3(kBackground);
    rs.splatThresholdPx = 0;
    rs.nearPlane = protocol::fitClipRange(cam, s.sphereBounds()).nearPlane;
    const view::Image flat = reference::renderReference(s, cam, kWidth, kHeight, rs).image;
    rs.ambientOcclusion = true;
    const view::Image sampled = reference::renderReference(s, cam, kWidth, kHeight, rs).image;

    gl::FrameSettings fs;
    fs.background = kBackground;
    fs.splatThresholdPx = 0;
    gl::FrameRenderer r(test::testEngine());
    r.render(scene, cam, kWidth, kHeight, fs);
    const view::Image plain = r.read();
    const std::vector<std::uint32_t> plainIds = r.readIds();
    fs.ambientOcclusion = true;
    const gl::FrameStats withAo = r.render(scene, cam, kWidth, kHeight, fs);
    const view::Image occluded = r.read(true);
    EXPECT_EQ(r.readIds(), plainIds) << "shading only: the same glyphs at the same pixels";

    const double before = lumaError(plain, sampled), after = lumaError(occluded, sampled);
    SCOPED_TRACE(testing::Message() << "mean luma: flat " << meanLuma(flat) << ", sampled " << meanLuma(sampled) << ", GPU " << meanLuma(plain) << " / " << meanLuma(occluded)
                                    << "; mean |luma - sampled|: without " << before << ", with " << after);
    EXPECT_LT(meanLuma(sampled), meanLuma(flat) * 0.97) << "the reference's occlusion darkens";
    EXPECT_LT(meanLuma(occluded), meanLuma(plain) * 0.97) << "the GPU's occlusion darkens";
    EXPECT_LT(after, before * 0.5) << "screen-space occlusion moves the picture towards the sampled one";
    EXPECT_LE(test::compareImages(plain, flat, 3, kWidth * kHeight / 200, "ao-flat").differing, static_cast<std::uint64_t>(kWidth * kHeight / 200))
        << "without occlusion the shading is the reference's";

    // Every culling mode gives the same occluded picture (the occlusion reads only the G-buffer).
    for (protocol::CullingMode mode : {protocol::CullingMode::None, protocol::CullingMode::Both}) {
        gl::FrameSettings m = fs;
        m.culling = mode;
        gl::FrameRenderer other;
        other.render(scene, cam, kWidth, kHeight, m);
        other.render(scene, cam, kWidth, kHeight, m);
        // Against the CPU renderer's frame: the GL path's, but for rounding at silhouettes and in the depths the occlusion reads.
        const int tolerance = test::cpuEngine() ? 3 : 0;
        const auto budget = static_cast<std::uint64_t>(kWidth * kHeight / (test::cpuEngine() ? 100 : 1000));
        EXPECT_LE(test::compareImages(other.read(), occluded, tolerance, budget, "ao-modes").differing, budget) << protocol::cullingModeName(mode);
    }
    if (!test::cpuEngine()) {
        EXPECT_GT(withAo.glyphsDrawn(), 0u);
    }
}

// The cell outline: drawn over the shaded frame where no sphere is nearer, so every pixel it
// changes lies on a projected edge of the cell, in the outline's colour, and the glyphs drawn
// are the same.
TEST_F(AoGL, TheCellOutlineLiesOnTheCellsProjectedEdges) {
    data::ParticleSet s = data::generateSynthetic({"fcc", 3000, 2, 1.0});
    const protocol::Box3 b = s.sphereBounds();
    s.cell = data::SimulationCell{b.lo - 1.0, {glm::dvec3(b.hi.x - b.lo.x + 2, 0, 0), glm::dvec3(0, b.hi.y - b.lo.y + 2, 0), glm::dvec3(1.5, 0, b.hi.z - b.lo.z + 2)}};
    gl::Scene scene{data::ParticleSet(s)};
    const protocol::Camera cam = protocol::namedView(protocol::ViewName::Iso, b.inflated(3.0), double(kWidth) / kHeight);
    gl::FrameSettings fs;
    fs.background = kBackground;
    gl::FrameRenderer r(test::testEngine());
    r.render(scene, cam, kWidth, kHeight, fs);
    const view::Image plain = r.read();
    const std::vector<std::uint32_t> ids = r.readIds();
    fs.cellOutline = true;
    r.render(scene, cam, kWidth, kHeight, fs);
    const view::Image lined = r.read();
    EXPECT_EQ(r.readIds(), ids) << "shading only";
    // The edges projected (pixel coordinates, y down) with the camera's rotation and projection.
    const glm::dmat3 rot = protocol::viewRotation(cam);
    const double tanHalf = std::tan(glm::radians(cam.fovYDegrees) * 0.5), aspect = double(kWidth) / kHeight;
    auto project = [&](const glm::dvec3& world) {
        const glm::dvec3 v = rot * (world - cam.eye);
        return glm::dvec2((v.x / -v.z / (aspect * tanHalf) * 0.5 + 0.5) * kWidth, (0.5 - v.y / -v.z / tanHalf * 0.5) * kHeight);
    };
    std::vector<std::pair<glm::dvec2, glm::dvec2>> edges;
    for (int k = 0; k < 8; ++k)
        for (int axis = 0; axis < 3; ++axis)
            if (!(k & (1 << axis))) {
                auto corner = [&](int c) { return s.cell->corner + double(c & 1) * s.cell->edges[0] + double((c >> 1) & 1) * s.cell->edges[1] + double((c >> 2) & 1) * s.cell->edges[2]; };
                edges.emplace_back(project(corner(k)), project(corner(k | (1 << axis))));
            }
    auto distanceToEdges = [&](glm::dvec2 p) {
        double best = 1e30;
        for (const auto& [a, c] : edges) {
            const glm::dvec2 d = c - a;
            const double t = std::clamp(glm::dot(p - a, d) / glm::dot(d, d), 0.0, 1.0);
            best = std::min(best, glm::length(p - (a + t * d)));
        }
        return best;
    };
    std::uint64_t changed = 0, offEdge = 0, offColour = 0;
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x) {
            const std::size_t i = (static_cast<std::size_t>(y) * kWidth + x) * 4;
            if (std::equal(plain.rgba.begin() + i, plain.rgba.begin() + i + 3, lined.rgba.begin() + i)) continue;
            ++changed;
            offEdge += distanceToEdges({x + 0.5, y + 0.5}) > 1.5;
            offColour += std::abs(int(lined.rgba[i]) - 217) > 2 || std::abs(int(lined.rgba[i + 2]) - 230) > 2;
        }
    EXPECT_GT(changed, 300u) << "the outline shows";
    EXPECT_EQ(offEdge, 0u) << "pixels changed off the cell's projected edges";
    EXPECT_EQ(offColour, 0u) << "pixels changed to another colour than the outline's";
}

} // namespace
} // namespace glyphcast
