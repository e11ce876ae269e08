// The two engines of FrameRenderer draw the same picture (docs/RENDERING.md, "The CPU
// renderer"): the CPU ray caster's frames against the GL path's unculled ones (splats off, so
// both ray cast every glyph) and against the CPU reference, on the data and cameras the culling
// suite moves through; picks, depths and highlights alike; a scene held on the host for it.

#include "renderer/data/Synthetic.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/reference/CpuRaycaster.h"
#include "tests/support/GlSuite.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace glyphcast {
namespace {

constexpr int kWidth = 200, kHeight = 150;
const glm::vec3 kBackground(0.08f, 0.09f, 0.11f);

class CpuEngineGL : public test::GlSuite {
protected:
    static void SetUpTestSuite() {
        GlSuite::SetUpTestSuite();
        cpu = std::make_unique<gl::FrameRenderer>(protocol::RendererKind::Cpu);
    }
    static void TearDownTestSuite() {
        cpu.reset();
        GlSuite::TearDownTestSuite();
    }
    static gl::FrameSettings unculled() {
        gl::FrameSettings s;
        s.culling = protocol::CullingMode::None;
        s.splatThresholdPx = 0.0f;
        s.background = kBackground;
        return s;
    }
    // A frame of each engine; the pixels that differ (silhouettes' rounding, equal-depth ties)
    // stay within `budget` (a share of the frame's pixels).
    static void expectSamePicture(gl::Scene& scene, const protocol::Camera& cam, const std::string& name, double budget = 2e-3) {
        const gl::FrameSettings s = unculled();
        renderer->render(scene, cam, kWidth, kHeight, s);
        const view::Image gl = renderer->read();
        const gl::FrameStats st = cpu->render(scene, cam, kWidth, kHeight, s);
        EXPECT_EQ(st.tiles, static_cast<std::uint64_t>(((kWidth + 7) / 8) * ((kHeight + 7) / 8))) << name;
        const auto allowed = static_cast<std::uint64_t>(budget * kWidth * kHeight) + 2;
        EXPECT_LE(test::compareImages(cpu->read(), gl, 3, allowed, "engines-" + name).differing, allowed) << name;
    }
    static inline std::unique_ptr<gl::FrameRenderer> cpu;
};

data::ParticleSet synthetic(const char* kind, std::uint64_t n) {
    data::SyntheticParams p;
    p.kind = kind;
    p.count = n;
    return data::generateSynthetic(p);
}

TEST_F(CpuEngineGL, ACrystalAlongAPathWithJumpsIsTheGlPicture) {
    gl::Scene scene(synthetic("fcc", 40000));
    const protocol::Camera start = protocol::namedView(protocol::ViewName::Iso, scene.bounds(), double(kWidth) / kHeight);
    for (int f = 0; f < 6; ++f) {
        const double turn = f < 4 ? 3.0 * f : 150.0 + 40.0 * f;  // a drag, then jumps
        expectSamePicture(scene, protocol::orbit(start, glm::radians(turn), 0.1 * f), "crystal-" + std::to_string(f));
    }
}

TEST_F(CpuEngineGL, APlumeALiquidAndCamerasOnAndInsideTheDataAreTheGlPicture) {
    gl::Scene plume(synthetic("ablation", 40000));
    const protocol::Camera side = protocol::namedView(protocol::ViewName::Side, plume.bounds(), double(kWidth) / kHeight);
    expectSamePicture(plume, side, "plume");
    gl::Scene liquid(synthetic("liquid", 30000));
    const protocol::Box3 b = liquid.bounds();
    const glm::dvec3 c = b.centre();
    expectSamePicture(liquid, test::lookAt({c.x, c.y, b.hi.z}, c, 50), "on-the-boundary");
    expectSamePicture(liquid, test::lookAt(c, c + glm::dvec3(1, 0.4, 0.2), 70), "inside");
    // Far: most spheres under a pixel, which the GL path (splats off) and the rays both sample
    // at pixel centres.
    expectSamePicture(liquid, protocol::dolly(protocol::namedView(protocol::ViewName::Front, b, double(kWidth) / kHeight), 6.0), "far", 5e-3);
}

TEST_F(CpuEngineGL, OneSphereOverManyCellsAndSixteenBitPositionsAreTheGlPicture) {
    data::ParticleSet s = synthetic("random", 20000);
    s.radii.assign(s.size(), 0.6f);
    s.radii[123] = 25.0f;  // spans many cells
    gl::Scene big(std::move(s), {10, 10, 10});
    expectSamePicture(big, protocol::namedView(protocol::ViewName::Iso, big.bounds(), double(kWidth) / kHeight), "big-sphere");
    gl::Scene quantized(synthetic("crack", 40000), {15, 15, 15}, data::PositionStorage::Quantized16);
    expectSamePicture(quantized, protocol::namedView(protocol::ViewName::Front, quantized.bounds(), double(kWidth) / kHeight), "16bit");
}

TEST_F(CpuEngineGL, PicksDepthsAndHighlightsAreTheGlPaths) {
    gl::Scene scene(synthetic("crack", 30000));
    const protocol::Camera cam = protocol::namedView(protocol::ViewName::Iso, scene.bounds(), double(kWidth) / kHeight);
    gl::FrameSettings s = unculled();
    renderer->render(scene, cam, kWidth, kHeight, s);
    cpu->render(scene, cam, kWidth, kHeight, s);
    const std::vector<std::uint32_t> glIds = renderer->readIds(), cpuIds = cpu->readIds();
    ASSERT_EQ(glIds.size(), cpuIds.size());
    std::size_t same = 0, covered = 0;
    for (std::size_t i = 0; i < glIds.size(); ++i) {
        covered += glIds[i] != 0;
        same += glIds[i] == cpuIds[i];
    }
    EXPECT_GT(covered, glIds.size() / 4);
    EXPECT_GE(same, glIds.size() - glIds.size() / 500) << "ids differ only at silhouettes and ties";
    for (int y = 10; y < kHeight; y += 37)
        for (int x = 7; x < kWidth; x += 41) EXPECT_EQ(cpu->idAt(x, y), cpuIds[static_cast<std::size_t>(y) * kWidth + static_cast<std::size_t>(x)]) << x << "," << y;
    const view::Image glDepth = renderer->read(true), cpuDepth = cpu->read(true);
    std::size_t close = 0, both = 0;
    for (std::size_t i = 0; i < glDepth.viewDepth.size(); ++i) {
        if (!std::isfinite(glDepth.viewDepth[i]) || !std::isfinite(cpuDepth.viewDepth[i])) continue;
        ++both;
        close += std::abs(glDepth.viewDepth[i] - cpuDepth.viewDepth[i]) <= 1e-4f * glDepth.viewDepth[i];
    }
    EXPECT_GE(close, both - both / 500) << "view distances as the GL path's";
    // A pick's highlight: tinted and ringed on the host as the GL pass draws it.
    const std::uint32_t picked = cpuIds[static_cast<std::size_t>(kHeight / 2) * kWidth + kWidth / 2];
    ASSERT_NE(picked, 0u);
    s.highlight = {picked, 0};
    renderer->render(scene, cam, kWidth, kHeight, s);
    cpu->render(scene, cam, kWidth, kHeight, s);
    const auto allowed = static_cast<std::uint64_t>(2e-3 * kWidth * kHeight) + 2;
    EXPECT_LE(test::compareImages(cpu->read(), renderer->read(), 3, allowed, "engines-highlight").differing, allowed);
}

TEST_F(CpuEngineGL, AHostSceneHoldsNoGpuCopyAndDrawsTheSame) {
    const data::ParticleSet set = synthetic("liquid", 20000);
    gl::Scene gpu{data::ParticleSet(set)};
    gl::Scene host(data::ParticleSet(set), {15, 15, 15}, data::PositionStorage::Float, 0, true, gl::Residency::Host);
    EXPECT_EQ(host.gpuBytes(), 0u);
    ASSERT_NE(host.sphereTree(), nullptr);
    EXPECT_GT(host.hostBytes(), host.particles().hostBytes() + host.sphereTree()->bytes() - 1);
    const protocol::Camera cam = protocol::namedView(protocol::ViewName::Top, host.bounds(), double(kWidth) / kHeight);
    cpu->render(gpu, cam, kWidth, kHeight, unculled());
    const view::Image fromGpu = cpu->read();
    cpu->render(host, cam, kWidth, kHeight, unculled());
    EXPECT_EQ(test::compareImages(cpu->read(), fromGpu, 0, 0, "host-scene").differing, 0u);
    EXPECT_THROW(renderer->render(host, cam, kWidth, kHeight, unculled()), std::logic_error) << "the GL path has no GPU copy to draw";
}

TEST_F(CpuEngineGL, AutoPicksTheCpuRendererOnASoftwareRasteriser) {
    const bool software = context->renderer().find("llvmpipe") != std::string::npos;
    EXPECT_EQ(gl::FrameRenderer::resolve(protocol::RendererKind::Auto), software ? protocol::RendererKind::Cpu : protocol::RendererKind::Gl);
    EXPECT_EQ(gl::FrameRenderer::resolve(protocol::RendererKind::Gl), protocol::RendererKind::Gl);
    EXPECT_EQ(cpu->engine(), protocol::RendererKind::Cpu);
}

} // namespace
} // namespace glyphcast
