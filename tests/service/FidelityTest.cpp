// Frames say what they give up against the full-quality reference (the header's approximation
// flags, docs/PROTOCOL.md): an interactive frame at a reduced scale says so and its still does
// not; a view where glyphs are narrower than the splat threshold says "splats" and a near one
// does not; a server holding 16-bit positions says so on every frame.

#include "protocol/Camera.h"
#include "protocol/FrameHeader.h"
#include "protocol/Messages.h"
#include "server/service/RenderService.h"

#include "tests/support/ServiceViewer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace glyphcast {
namespace {

using namespace std::chrono_literals;
using test::Viewer;

std::vector<protocol::FrameHeader> headers(Viewer& v) {
    std::vector<protocol::FrameHeader> out;
    for (const auto& m : v.takeFrames()) {
        std::string error;
        const auto h = protocol::decodeFrameHeader(std::span(reinterpret_cast<const std::uint8_t*>(m->data()), m->size()), &error);
        EXPECT_TRUE(h) << error;
        if (h) out.push_back(*h);
    }
    return out;
}

class FidelityGL : public ::testing::Test {
protected:
    void start(data::PositionStorage positions) {
        service::ServiceConfig sc;
        sc.datasets = {{"crack", "synthetic:crack?n=3000"}};
        sc.stillDelay = 100ms;
        sc.positions = positions;
        service_ = std::make_unique<service::RenderService>(sc);
        bounds_ = service_->datasets()[0].bounds;
    }
    protocol::Camera view(double distance, double radians = 0.0) const {
        return protocol::orbit(protocol::dolly(protocol::namedView(protocol::ViewName::Iso, bounds_, 160.0 / 96.0), distance), radians, 0.0);
    }
    // The frame the camera's move brings (interactive), then the still after it (both taken
    // by kind: under a sanitizer the still may already be in when the first stats are read).
    std::pair<protocol::FrameHeader, protocol::FrameHeader> moveAndStop(Viewer& v, const protocol::Camera& c) {
        v.show(c);
        EXPECT_TRUE(v.next("stats"));
        EXPECT_TRUE(v.next("stats"));
        const std::vector<protocol::FrameHeader> frames = headers(v);
        const auto moving = std::find_if(frames.begin(), frames.end(), [](const auto& h) { return h.kind == protocol::FrameKind::Interactive; });
        const auto still = std::find_if(frames.rbegin(), frames.rend(), [](const auto& h) { return h.kind == protocol::FrameKind::Still; });
        EXPECT_TRUE(moving != frames.end() && still != frames.rend()) << frames.size() << " frames";
        if (moving == frames.end() || still == frames.rend()) return {};
        return {*moving, *still};
    }
    std::unique_ptr<service::RenderService> service_;
    protocol::Box3 bounds_;
};

TEST_F(FidelityGL, AReducedScaleAndSplatsAreNamedAndTheStillIsExact) {
    start(data::PositionStorage::Float);
    Viewer v(*service_);
    v.apply(protocol::Viewport{160, 96, 1.0});
    protocol::Settings s;
    s.interactiveScale = 0.5;
    v.apply(s);
    v.show(view(0.6));
    ASSERT_TRUE(v.next("stats"));
    ASSERT_TRUE(v.next("stats"));  // the first still
    (void)v.takeFrames();

    // Near: glyphs of several pixels, no splat anywhere.
    const auto [moving, still] = moveAndStop(v, view(0.6, 0.05));
    EXPECT_TRUE(moving.reducedScale);
    EXPECT_EQ(moving.width, 80u);
    EXPECT_FALSE(moving.splats);
    EXPECT_FALSE(moving.quantized);
    EXPECT_FALSE(still.reducedScale);
    EXPECT_EQ(still.width, 160u);
    EXPECT_FALSE(still.splats);
    EXPECT_FALSE(still.quantized);
    EXPECT_EQ(still.codec, protocol::Codec::Png) << "nothing given up: the reference's picture";

    // Far: glyphs under a pixel are splats, in the still too.
    const auto [farMoving, farStill] = moveAndStop(v, view(12.0));
    EXPECT_TRUE(farMoving.splats);
    EXPECT_TRUE(farStill.splats);
    EXPECT_FALSE(farStill.reducedScale);

    // Full scale while moving: the scale is not named.
    s.interactiveScale = 1.0;
    v.apply(s);
    (void)v.next("stats");
    (void)v.next("stats");
    (void)v.takeFrames();
    const auto [fullMoving, fullStill] = moveAndStop(v, view(0.6, 0.1));
    EXPECT_FALSE(fullMoving.reducedScale);
    EXPECT_EQ(fullMoving.codec, protocol::Codec::Jpeg);
    EXPECT_FALSE(fullStill.splats);
}

TEST_F(FidelityGL, SixteenBitPositionsAreNamedOnEveryFrame) {
    start(data::PositionStorage::Quantized16);
    Viewer v(*service_);
    v.apply(protocol::Viewport{160, 96, 1.0});
    v.show(view(0.6));
    ASSERT_TRUE(v.next("stats"));
    ASSERT_TRUE(v.next("stats"));
    (void)v.takeFrames();
    const auto [moving, still] = moveAndStop(v, view(0.6, 0.05));
    EXPECT_TRUE(moving.quantized);
    EXPECT_TRUE(still.quantized);
    EXPECT_FALSE(still.splats);
}

} // namespace
} // namespace glyphcast
