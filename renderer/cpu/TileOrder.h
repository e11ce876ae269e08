#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace glyphcast::cpu {

// The even bits of v packed together: one coordinate of a 2-D Morton code.
inline std::uint32_t evenBits(std::uint32_t v) {
    v &= 0x55555555u;
    v = (v | (v >> 1)) & 0x33333333u;
    v = (v | (v >> 2)) & 0x0f0f0f0fu;
    v = (v | (v >> 4)) & 0x00ff00ffu;
    return (v | (v >> 8)) & 0x0000ffffu;
}

// The tiles of a tilesX x tilesY frame (index ty * tilesX + tx) in Morton order: the tiles a
// thread of the ray caster takes one after the other are neighbours in both directions, so the
// nodes and particles one read are still in cache for the next (a large set's tree and
// particles are far larger than any cache). Walked code by code over the square of a power of
// two that holds the tiles: no sort.
inline std::vector<std::uint32_t> mortonTileOrder(int tilesX, int tilesY) {
    std::vector<std::uint32_t> order;
    order.reserve(static_cast<std::size_t>(std::max(tilesX, 0)) * static_cast<std::size_t>(std::max(tilesY, 0)));
    std::uint32_t side = 1;
    while (side < static_cast<std::uint32_t>(std::max(tilesX, tilesY))) side *= 2;
    for (std::uint32_t code = 0; code < side * side; ++code) {
        const std::uint32_t tx = evenBits(code), ty = evenBits(code >> 1);
        if (tx < static_cast<std::uint32_t>(tilesX) && ty < static_cast<std::uint32_t>(tilesY)) order.push_back(ty * static_cast<std::uint32_t>(tilesX) + tx);
    }
    return order;
}

} // namespace glyphcast::cpu
