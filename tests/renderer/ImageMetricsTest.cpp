#include "renderer/reference/ImageMetrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace glyphcast {
namespace {

view::Image gradient(int w, int h) {
    view::Image im;
    im.width = w;
    im.height = h;
    im.rgba.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            std::uint8_t* p = im.pixel(x, y);
            p[0] = static_cast<std::uint8_t>(x * 255 / (w - 1));
            p[1] = static_cast<std::uint8_t>(y * 255 / (h - 1));
            p[2] = static_cast<std::uint8_t>((x + y) % 256);
            p[3] = 255;
        }
    return im;
}

TEST(ImageMetrics, IdenticalImagesAreExact) {
    const view::Image a = gradient(64, 48);
    const reference::ImageError e = reference::compareToReference(a, a);
    EXPECT_TRUE(std::isinf(e.psnr));
    EXPECT_DOUBLE_EQ(e.ssim, 1.0);
    EXPECT_EQ(e.differingShare, 0.0);
    EXPECT_EQ(e.largest, 0);
}

TEST(ImageMetrics, PsnrFollowsTheMeanSquaredError) {
    const view::Image a = gradient(64, 48);
    view::Image b = a;
    // Every red channel off by 4 (green and blue exact): MSE = 16 / 3 over RGB.
    for (std::size_t i = 0; i < b.rgba.size(); i += 4) b.rgba[i] = static_cast<std::uint8_t>(b.rgba[i] < 128 ? b.rgba[i] + 4 : b.rgba[i] - 4);
    const reference::ImageError e = reference::compareToReference(b, a);
    EXPECT_NEAR(e.psnr, 10.0 * std::log10(255.0 * 255.0 / (16.0 / 3.0)), 1e-9);
    EXPECT_DOUBLE_EQ(e.differingShare, 1.0);
    EXPECT_DOUBLE_EQ(e.visibleShare, 1.0);
    EXPECT_EQ(e.largest, 4);
    EXPECT_GT(e.ssim, 0.95);  // a small uniform shift keeps the structure
}

TEST(ImageMetrics, SsimFallsWithNoise) {
    const view::Image a = gradient(96, 96);
    view::Image b = a;
    std::mt19937 rng(1);
    std::uniform_int_distribution<int> noise(-40, 40);
    for (std::size_t i = 0; i < b.rgba.size(); ++i)
        if (i % 4 != 3) b.rgba[i] = static_cast<std::uint8_t>(std::clamp(b.rgba[i] + noise(rng), 0, 255));
    const reference::ImageError e = reference::compareToReference(b, a);
    EXPECT_LT(e.ssim, 0.9);
    EXPECT_LT(e.psnr, 30.0);
    EXPECT_THROW(reference::compareToReference(gradient(10, 10), gradient(10, 11)), std::invalid_argument);
}

TEST(ImageMetrics, BilinearResizeKeepsFlatAreasAndSize) {
    view::Image flat = gradient(8, 8);
    for (std::size_t i = 0; i < flat.rgba.size(); ++i) flat.rgba[i] = 77;
    const view::Image up = reference::resizeBilinear(flat, 32, 24);
    EXPECT_EQ(up.width, 32);
    EXPECT_EQ(up.height, 24);
    for (std::uint8_t v : up.rgba) EXPECT_EQ(v, 77);
    const view::Image same = reference::resizeBilinear(gradient(16, 16), 16, 16);
    EXPECT_TRUE(same.rgba == gradient(16, 16).rgba);
}

} // namespace
} // namespace glyphcast
