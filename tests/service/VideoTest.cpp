// The interactive video stream through the render service, without the network, on llvmpipe:
// a session that asks for H.264 gets it (a key frame first, deltas after, a key frame again
// when asked or resized), its pictures decode to what its lossless still shows, stills stay
// PNG, the encoder is counted while it lives, and a session that asks for nothing the server
// codes, or for JPEG again, gets JPEG.

#include "protocol/Camera.h"
#include "protocol/FrameHeader.h"
#include "protocol/Messages.h"
#include "renderer/reference/ImageMetrics.h"
#include "server/encode/ImageFile.h"
#include "server/encode/VideoEncoder.h"
#include "server/service/RenderService.h"

#include "tests/support/ServiceViewer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <deque>
#include <memory>
#include <string>
#include <vector>

namespace glyphcast {
namespace {

using namespace std::chrono_literals;
using test::Viewer;

struct Frame {
    protocol::FrameHeader header;
    std::vector<std::uint8_t> payload;
};

std::vector<Frame> decoded(const std::deque<std::shared_ptr<const std::string>>& messages) {
    std::vector<Frame> out;
    for (const auto& m : messages) {
        const auto* bytes = reinterpret_cast<const std::uint8_t*>(m->data());
        std::string error;
        const auto h = protocol::decodeFrameHeader(std::span(bytes, m->size()), &error);
        EXPECT_TRUE(h) << error;
        if (h) out.push_back({*h, std::vector<std::uint8_t>(bytes + protocol::FrameHeader::kBytes, bytes + m->size())});
    }
    return out;
}

class VideoGL : public ::testing::Test {
protected:
    void SetUp() override {
        if (!encode::videoAvailable()) GTEST_SKIP() << "built without video";
        service::ServiceConfig sc;
        sc.datasets = {{"crack", "synthetic:crack?n=3000"}};
        sc.stillDelay = 300ms;
        service_ = std::make_unique<service::RenderService>(sc);
        const protocol::DatasetInfo info = service_->datasets()[0];
        bounds_ = info.bounds;
    }
    protocol::Camera turned(double radians) const {
        return protocol::orbit(protocol::namedView(protocol::ViewName::Iso, bounds_, 160.0 / 96.0), radians, 0.0);
    }
    // The frames of `moves` camera moves, each waited for (its stats acknowledged).
    std::vector<Frame> move(Viewer& v, int moves, double from) {
        for (int k = 0; k < moves; ++k) {
            v.show(turned(from + 0.01 * k));
            EXPECT_TRUE(v.next("stats"));
        }
        return decoded(v.takeFrames());
    }
    std::unique_ptr<service::RenderService> service_;
    protocol::Box3 bounds_;
};

protocol::Settings codecs(std::vector<std::string> names) {
    protocol::Settings s;
    s.codecs = std::move(names);
    return s;
}

TEST_F(VideoGL, ASessionAskingForVideoGetsKeyThenDeltasThatDecodeToItsStill) {
    const auto welcome = service_->welcome(0);
    EXPECT_EQ(welcome.codecs, (std::vector<std::string>{"h264", "jpeg", "png"}));
    Viewer v(*service_);
    v.apply(codecs({"vp9", "h264", "jpeg"}));  // unknown names are passed over
    v.apply(protocol::Viewport{161, 96, 1.0});  // odd: the video is padded, the frame is not
    const std::vector<Frame> frames = move(v, 4, 0.0);
    ASSERT_EQ(frames.size(), 4u);
    for (std::size_t k = 0; k < frames.size(); ++k) {
        EXPECT_EQ(frames[k].header.codec, protocol::Codec::H264) << k;
        EXPECT_EQ(frames[k].header.kind, protocol::FrameKind::Interactive);
        EXPECT_EQ(frames[k].header.keyFrame, k == 0) << "a key frame first, then deltas: " << k;
        EXPECT_EQ(frames[k].header.width, 161u);
    }
    EXPECT_EQ(service_->stats().videoEncoders, 1u);
    EXPECT_GT(service_->stats().videoEncoderBytes, 161u * 96u);
    EXPECT_EQ(service_->stats().keyFrames, 1u);

    // Held still: the lossless still of the last camera, which the last video picture showed.
    ASSERT_TRUE(v.next("stats", 5s));
    const std::vector<Frame> still = decoded(v.takeFrames());
    ASSERT_EQ(still.size(), 1u);
    EXPECT_EQ(still[0].header.codec, protocol::Codec::Png);
    EXPECT_FALSE(still[0].header.keyFrame);
    encode::VideoDecoder decoder;
    view::Image picture;
    for (const Frame& f : frames) picture = decoder.decode(f.payload, 161, 96);
    const view::Image lossless = encode::decodeImage(still[0].payload);
    const reference::ImageError e = reference::compareToReference(picture, lossless);
    EXPECT_GT(e.psnr, 30.0) << "the video picture is the still within the codec's loss";
    EXPECT_GT(e.ssim, 0.95);
}

TEST_F(VideoGL, KeyFramesComeWhenAskedAndOnAResizeAndJpegFreesTheEncoder) {
    Viewer v(*service_);
    v.apply(codecs({"h264"}));
    v.apply(protocol::Viewport{128, 96, 1.0});
    std::vector<Frame> frames = move(v, 3, 0.0);
    ASSERT_EQ(frames.size(), 3u);
    EXPECT_TRUE(frames[0].header.keyFrame);
    EXPECT_FALSE(frames[2].header.keyFrame);

    v.apply(protocol::KeyFrameRequest{});  // a decoder that lost its place
    ASSERT_TRUE(v.next("stats"));
    frames = decoded(v.takeFrames());
    ASSERT_EQ(frames.size(), 1u) << "the request alone brings a frame";
    EXPECT_TRUE(frames[0].header.keyFrame);
    encode::VideoDecoder fresh;  // starts there with nothing before it
    EXPECT_NO_THROW(fresh.decode(frames[0].payload, 128, 96));
    frames = move(v, 2, 0.1);
    ASSERT_EQ(frames.size(), 2u);
    EXPECT_FALSE(frames[0].header.keyFrame) << "one key frame a request";

    v.apply(protocol::Viewport{96, 64, 1.0});
    frames = move(v, 2, 0.2);
    ASSERT_FALSE(frames.empty());
    EXPECT_TRUE(frames[0].header.keyFrame) << "a new size starts a new stream";
    EXPECT_EQ(frames[0].header.width, 96u);
    protocol::Settings half;
    half.interactiveScale = 0.5;
    v.apply(half);
    ASSERT_TRUE(v.next("stats"));
    frames = decoded(v.takeFrames());
    ASSERT_EQ(frames.size(), 1u);
    EXPECT_TRUE(frames[0].header.keyFrame) << "so does a new interactive scale";
    EXPECT_EQ(frames[0].header.width, 48u);

    v.apply(codecs({"jpeg"}));
    ASSERT_TRUE(v.next("stats"));
    frames = move(v, 2, 0.3);
    ASSERT_FALSE(frames.empty());
    for (const Frame& f : frames) EXPECT_EQ(f.header.codec, protocol::Codec::Jpeg);
    EXPECT_EQ(service_->stats().videoEncoders, 0u) << "a session back on JPEG holds no encoder";
    EXPECT_EQ(service_->stats().videoEncoderBytes, 0u);
}

TEST_F(VideoGL, ASessionAskingForNothingTheServerCodesGetsJpeg) {
    Viewer v(*service_);
    v.apply(codecs({"av1", "vp9"}));
    v.apply(protocol::Viewport{96, 64, 1.0});
    const std::vector<Frame> frames = move(v, 2, 0.0);
    ASSERT_EQ(frames.size(), 2u);
    for (const Frame& f : frames) EXPECT_EQ(f.header.codec, protocol::Codec::Jpeg);
    EXPECT_EQ(service_->stats().videoEncoders, 0u);
}

} // namespace
} // namespace glyphcast
