// The interactive video stream's encoder (H.264, libx264): pictures decode back within the
// codec's loss, key frames come first and when asked and carry what a decoder needs to start,
// odd sizes are cropped back, and the budget holds the bytes a second to it.

#include "server/encode/VideoEncoder.h"

#include "renderer/reference/ImageMetrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

namespace glyphcast {
namespace {

using Clock = encode::VideoEncoder::Clock;

// Shaded discs on a dark ground turning about the centre by `angle` radians: a rendered
// orbit's look and motion.
view::Image discs(int w, int h, double angle, int count = 60) {
    view::Image img;
    img.width = w;
    img.height = h;
    img.rgba.assign(static_cast<std::size_t>(w) * h * 4, 0);
    for (std::size_t i = 3; i < img.rgba.size(); i += 4) img.rgba[i] = 255;
    for (int k = 0; k < count; ++k) {
        const double r0 = 0.1 + 0.35 * ((k * 37) % 100) / 100.0, a0 = k * 2.399 + angle;
        const double cx = w * (0.5 + r0 * std::cos(a0)), cy = h * (0.5 + r0 * std::sin(a0)), radius = 4 + (k * 13) % 11;
        const std::uint8_t colour[3] = {static_cast<std::uint8_t>(60 + (k * 53) % 190), static_cast<std::uint8_t>(60 + (k * 97) % 190),
                                        static_cast<std::uint8_t>(60 + (k * 29) % 190)};
        for (int y = std::max(0, int(cy - radius)); y <= std::min(h - 1, int(cy + radius)); ++y)
            for (int x = std::max(0, int(cx - radius)); x <= std::min(w - 1, int(cx + radius)); ++x) {
                const double dx = (x + 0.5 - cx) / radius, dy = (y + 0.5 - cy) / radius, d2 = dx * dx + dy * dy;
                if (d2 > 1) continue;
                const double shade = 0.3 + 0.7 * std::sqrt(1 - d2) * std::clamp(0.6 - 0.4 * dx - 0.4 * dy, 0.0, 1.0);
                std::uint8_t* p = img.pixel(x, y);
                for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>(std::min(255.0, colour[c] * shade + 30 * shade * shade));
            }
    }
    return img;
}

// The colour conversion in front of the encoder: libyuv's (where built in) and the portable
// loop give the same full-range planes, within a level of rounding, padding included; white,
// black and a saturated red land where JFIF's matrix puts them.
TEST(VideoEncoder, TheColourConversionIsJfifsAndBothPathsAgree) {
    const int width = 161, height = 97, w = 162, h = 98;
    view::Image img = discs(width, height, 0.3, 80);
    img.pixel(0, 0)[0] = img.pixel(0, 0)[1] = img.pixel(0, 0)[2] = 255;  // white in the first 2 x 2 block
    img.pixel(1, 0)[0] = img.pixel(1, 0)[1] = img.pixel(1, 0)[2] = 255;
    img.pixel(0, 1)[0] = img.pixel(0, 1)[1] = img.pixel(0, 1)[2] = 255;
    img.pixel(1, 1)[0] = img.pixel(1, 1)[1] = img.pixel(1, 1)[2] = 255;
    for (int y = 2; y < 4; ++y)
        for (int x = 2; x < 4; ++x) {
            img.pixel(x, y)[0] = 255;  // red in the second
            img.pixel(x, y)[1] = img.pixel(x, y)[2] = 0;
        }
    struct Planes {
        std::vector<std::uint8_t> y = std::vector<std::uint8_t>(162 * 98), u = std::vector<std::uint8_t>(81 * 49), v = std::vector<std::uint8_t>(81 * 49);
    } fast, plain;
    encode::detail::rgbaToJ420(img.rgba.data(), width, height, fast.y.data(), w, fast.u.data(), w / 2, fast.v.data(), w / 2, w, h);
    encode::detail::rgbaToJ420(img.rgba.data(), width, height, plain.y.data(), w, plain.u.data(), w / 2, plain.v.data(), w / 2, w, h, true);
    EXPECT_EQ(plain.y[0], 255);
    EXPECT_EQ(plain.u[0], 128);
    EXPECT_EQ(plain.v[0], 128);
    EXPECT_EQ(plain.y[2 * w + 2], 76);   // 0.299 * 255
    EXPECT_EQ(plain.u[1 * (w / 2) + 1], 85);   // 128 - 0.168736 * 255
    EXPECT_EQ(plain.v[1 * (w / 2) + 1], 255);  // 128 + 0.5 * 255, clamped
    EXPECT_EQ(plain.y[5 * w + width], plain.y[5 * w + width - 1]) << "the padded column repeats the last";
    EXPECT_EQ(plain.y[height * w + 7], plain.y[(height - 1) * w + 7]) << "the padded row repeats the last";
    int worst = 0;
    for (std::size_t i = 0; i < fast.y.size(); ++i) worst = std::max(worst, std::abs(fast.y[i] - plain.y[i]));
    for (std::size_t i = 0; i < fast.u.size(); ++i) worst = std::max({worst, std::abs(fast.u[i] - plain.u[i]), std::abs(fast.v[i] - plain.v[i])});
    EXPECT_LE(worst, 2) << (encode::detail::haveLibyuv() ? "libyuv against the portable loop" : "the portable loop twice");
}

TEST(VideoEncoder, AnOrbitDecodesBackWithinTheCodecsLoss) {
    if (!encode::videoAvailable()) GTEST_SKIP() << "built without video";
    encode::VideoEncoder encoder(320, 240);
    encode::VideoDecoder decoder;
    const auto t0 = Clock::now();
    double worstPsnr = 1e9;
    std::size_t keys = 0;
    for (int k = 0; k < 20; ++k) {
        const view::Image picture = discs(320, 240, k * 0.0175);
        const encode::VideoPacket packet = encoder.encode(picture, t0 + std::chrono::milliseconds(33 * k));
        ASSERT_FALSE(packet.bytes.empty());
        keys += packet.key;
        if (k == 0) {
            EXPECT_TRUE(packet.key) << "a stream starts with a key frame";
            EXPECT_EQ(encode::h264CodecString(packet.bytes).substr(0, 5), "avc1.") << "its parameter sets say what decodes it";
        } else {
            EXPECT_EQ(encode::h264CodecString(packet.bytes), "") << "delta frames carry no parameter sets";
        }
        const view::Image back = decoder.decode(packet.bytes, 320, 240);
        worstPsnr = std::min(worstPsnr, reference::compareToReference(back, picture).psnr);
    }
    EXPECT_EQ(keys, 1u) << "one key frame, then deltas";
    EXPECT_GT(worstPsnr, 30.0);  // hard-edged discs at 320 x 240, crf 26
    EXPECT_EQ(encoder.frames(), 20u);
    EXPECT_GT(encoder.memoryBytes(), 320u * 240u * 3u / 2u);
}

TEST(VideoEncoder, AKeyFrameWhenAskedStartsAFreshDecoder) {
    if (!encode::videoAvailable()) GTEST_SKIP() << "built without video";
    encode::VideoEncoder encoder(161, 97);  // odd: padded, cropped back
    const auto t0 = Clock::now();
    std::vector<encode::VideoPacket> packets;
    for (int k = 0; k < 6; ++k) packets.push_back(encoder.encode(discs(161, 97, k * 0.02), t0 + std::chrono::milliseconds(40 * k), k == 4));
    EXPECT_TRUE(packets[4].key);
    EXPECT_FALSE(packets[3].key);
    EXPECT_FALSE(packets[5].key);
    EXPECT_NE(encode::h264CodecString(packets[4].bytes), "");
    {
        encode::VideoDecoder late;  // a viewer that lost its place: nothing decodes before the key frame
        EXPECT_THROW(late.decode(packets[3].bytes, 161, 97), encode::VideoError);
    }
    encode::VideoDecoder fresh;
    for (int k = 4; k < 6; ++k) {
        const view::Image back = fresh.decode(packets[k].bytes, 161, 97);
        ASSERT_EQ(back.width, 161);
        ASSERT_EQ(back.height, 97);
        EXPECT_GT(reference::compareToReference(back, discs(161, 97, k * 0.02)).psnr, 25.0) << "a picture misdecoded is under 15 dB";
    }
    EXPECT_THROW(encoder.encode(discs(160, 96, 0), t0), encode::VideoError) << "a picture of another size";
    EXPECT_THROW(encode::VideoEncoder(0, 10), encode::VideoError);
}

// Bytes a second of an orbit at `fps` whose every frame changes a lot (many discs, fast turns).
double kbpsOf(encode::VideoEncoder& encoder, int frames, int first, Clock::time_point t0, double fps = 30) {
    std::size_t bytes = 0;
    for (int k = first; k < first + frames; ++k)
        bytes += encoder.encode(discs(320, 240, k * 0.09, 400), t0 + std::chrono::milliseconds(static_cast<long>(k * 1000 / fps))).bytes.size();
    return bytes * 8.0 / 1000.0 / (frames / fps);
}

TEST(VideoEncoder, TheBudgetHoldsTheRateAndChangesWithoutAKeyFrame) {
    if (!encode::videoAvailable()) GTEST_SKIP() << "built without video";
    const auto t0 = Clock::now();
    encode::VideoEncoder free(320, 240);
    const double unbudgeted = kbpsOf(free, 60, 0, t0);
    encode::VideoEncoder held(320, 240, {.maxKbps = static_cast<int>(unbudgeted / 4)});
    const double budget = unbudgeted / 4;
    kbpsOf(held, 30, 0, t0);  // the first second: the key frame and the buffer filling
    const double steady = kbpsOf(held, 60, 30, t0);
    EXPECT_LT(steady, budget * 1.1) << "unbudgeted " << unbudgeted << " kbit/s";
    EXPECT_GT(steady, budget * 0.5) << "the budget is used, not starved";
    // Half the budget from the next frame on, in place: no key frame, the rate follows.
    held.setMaxKbps(static_cast<int>(budget / 2));
    std::size_t keys = 0, bytes = 0;
    for (int k = 90; k < 150; ++k) {
        const encode::VideoPacket p = held.encode(discs(320, 240, k * 0.09, 400), t0 + std::chrono::milliseconds(k * 1000 / 30));
        keys += p.key;
        if (k >= 105) bytes += p.bytes.size();
    }
    EXPECT_EQ(keys, 0u);
    EXPECT_LT(bytes * 8.0 / 1000.0 / 1.5, budget / 2 * 1.15);
}

TEST(VideoEncoder, TheBudgetIsABudgetOfTimeWhateverThePaceOfFrames) {
    if (!encode::videoAvailable()) GTEST_SKIP() << "built without video";
    const auto t0 = Clock::now();
    encode::VideoEncoder free(320, 240);
    const double unbudgeted = kbpsOf(free, 40, 0, t0, 5);  // 5 frames a second: a slow renderer
    const double budget = unbudgeted / 4;
    encode::VideoEncoder held(320, 240, {.maxKbps = static_cast<int>(budget)});
    kbpsOf(held, 10, 0, t0, 5);
    const double steady = kbpsOf(held, 30, 10, t0, 5);
    EXPECT_LT(steady, budget * 1.1) << "unbudgeted " << unbudgeted << " kbit/s";
    EXPECT_GT(steady, budget * 0.5) << "a frame gets the budget of the time it took, not a 30th of a second's";
}

} // namespace
} // namespace glyphcast
