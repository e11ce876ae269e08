#pragma once

#include <cstdint>
#include <vector>

namespace glyphcast::view {

// An RGBA8 image, rows top to bottom, optionally with the view distance of each pixel
// (world units along the view direction; +inf where nothing was drawn).
struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgba;
    std::vector<float> viewDepth;

    std::uint8_t* pixel(int x, int y) { return rgba.data() + 4 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)); }
    const std::uint8_t* pixel(int x, int y) const { return rgba.data() + 4 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)); }
    float depth(int x, int y) const { return viewDepth[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)]; }
};

} // namespace glyphcast::view