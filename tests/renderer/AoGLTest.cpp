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

#include <gtest/gtest.h>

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
    gl::FrameRenderer r;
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
        EXPECT_LE(test::compareImages(other.read(), occluded, 0, kWidth * kHeight / 1000, "ao-modes").differing, static_cast<std::uint64_t>(kWidth * kHeight / 1000))
            << protocol::cullingModeName(mode);
    }
    EXPECT_GT(withAo.glyphsDrawn(), 0u);
}

} // namespace
} // namespace glyphcast
