#include "renderer/reference/ImageMetrics.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <vector>

namespace glyphcast::reference {

ImageError compareToReference(const view::Image& image, const view::Image& reference) {
    if (image.width != reference.width || image.height != reference.height)
        throw std::invalid_argument("compareToReference: sizes differ");
    const std::size_t pixels = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
    ImageError e;
    double squared = 0;
    std::size_t differing = 0, visible = 0;
    std::vector<double> lumaA(pixels), lumaB(pixels);
    for (std::size_t i = 0; i < pixels; ++i) {
        int worst = 0;
        for (std::size_t c = 0; c < 3; ++c) {
            const int d = std::abs(static_cast<int>(image.rgba[4 * i + c]) - static_cast<int>(reference.rgba[4 * i + c]));
            squared += static_cast<double>(d) * d;
            worst = std::max(worst, d);
        }
        differing += worst > 0;
        visible += worst > 3;
        e.largest = std::max(e.largest, worst);
        auto luma = [&](const view::Image& im) {
            return 0.299 * im.rgba[4 * i] + 0.587 * im.rgba[4 * i + 1] + 0.114 * im.rgba[4 * i + 2];
        };
        lumaA[i] = luma(image);
        lumaB[i] = luma(reference);
    }
    const double mse = squared / static_cast<double>(3 * std::max<std::size_t>(pixels, 1));
    e.psnr = mse > 0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : std::numeric_limits<double>::infinity();
    e.differingShare = static_cast<double>(differing) / static_cast<double>(std::max<std::size_t>(pixels, 1));
    e.visibleShare = static_cast<double>(visible) / static_cast<double>(std::max<std::size_t>(pixels, 1));

    constexpr int kWindow = 8, kStride = 4;
    constexpr double c1 = (0.01 * 255) * (0.01 * 255), c2 = (0.03 * 255) * (0.03 * 255);
    double sum = 0;
    std::size_t windows = 0;
    for (int y = 0; y + kWindow <= image.height; y += kStride)
        for (int x = 0; x + kWindow <= image.width; x += kStride) {
            double ma = 0, mb = 0;
            for (int v = 0; v < kWindow; ++v)
                for (int u = 0; u < kWindow; ++u) {
                    const std::size_t i = static_cast<std::size_t>(y + v) * static_cast<std::size_t>(image.width) + static_cast<std::size_t>(x + u);
                    ma += lumaA[i];
                    mb += lumaB[i];
                }
            constexpr double n = kWindow * kWindow;
            ma /= n;
            mb /= n;
            double va = 0, vb = 0, cov = 0;
            for (int v = 0; v < kWindow; ++v)
                for (int u = 0; u < kWindow; ++u) {
                    const std::size_t i = static_cast<std::size_t>(y + v) * static_cast<std::size_t>(image.width) + static_cast<std::size_t>(x + u);
                    va += (lumaA[i] - ma) * (lumaA[i] - ma);
                    vb += (lumaB[i] - mb) * (lumaB[i] - mb);
                    cov += (lumaA[i] - ma) * (lumaB[i] - mb);
                }
            va /= n - 1;
            vb /= n - 1;
            cov /= n - 1;
            sum += ((2 * ma * mb + c1) * (2 * cov + c2)) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
            ++windows;
        }
    e.ssim = windows ? sum / static_cast<double>(windows) : 1.0;
    return e;
}

view::Image resizeBilinear(const view::Image& image, int width, int height) {
    view::Image out;
    out.width = width;
    out.height = height;
    out.rgba.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
    const double sx = static_cast<double>(image.width) / width, sy = static_cast<double>(image.height) / height;
    for (int y = 0; y < height; ++y) {
        const double fy = std::clamp((y + 0.5) * sy - 0.5, 0.0, static_cast<double>(image.height - 1));
        const int y0 = static_cast<int>(fy), y1 = std::min(y0 + 1, image.height - 1);
        const double ty = fy - y0;
        for (int x = 0; x < width; ++x) {
            const double fx = std::clamp((x + 0.5) * sx - 0.5, 0.0, static_cast<double>(image.width - 1));
            const int x0 = static_cast<int>(fx), x1 = std::min(x0 + 1, image.width - 1);
            const double tx = fx - x0;
            for (int c = 0; c < 4; ++c) {
                const double v = (image.pixel(x0, y0)[c] * (1 - tx) + image.pixel(x1, y0)[c] * tx) * (1 - ty) +
                                 (image.pixel(x0, y1)[c] * (1 - tx) + image.pixel(x1, y1)[c] * tx) * ty;
                out.pixel(x, y)[c] = static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
            }
        }
    }
    return out;
}

} // namespace glyphcast::reference