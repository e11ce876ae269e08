#pragma once

#include <bit>
#include <cstdint>

namespace glyphcast::dist {

// The depth IceT composites by. glyphcast's depth is reversed: near / distance, 1 at the near
// plane, falling towards 0 with distance, 0 the background (docs/RENDERING.md). IceT keeps the
// smaller value and takes 1.0 as the background. 1 - d would not do: far glyphs (d below 2^-24,
// the near/far 1e7 hard case) would round to 1.0 and vanish, and nearby depths would merge.
// Instead the map reverses the order of the float's bits. Positive floats order as their bit
// patterns do, so for d in [2^-126, 1] the pattern 0x40000000 - bits(d) is a normal float in
// [2^-126, 1) in the opposite order: every depth stays distinct and in order, none reaches 1.0
// (the background), and no denormal (which a flush-to-zero build of IceT would merge) comes out.
// Depths below 2^-126 (farther than 10^38 near planes) clamp to 2^-126.
inline constexpr std::uint32_t kOneBits = 0x3F800000u;       // 1.0f
inline constexpr std::uint32_t kSmallestNormal = 0x00800000u;  // 2^-126

inline float toIceTDepth(float reversed) {
    if (!(reversed > 0.0f)) return 1.0f;  // the background (and -0, NaN)
    std::uint32_t b = std::bit_cast<std::uint32_t>(reversed);
    if (b > kOneBits) b = kOneBits;                   // nearer than the near plane: cannot happen
    if (b <= kSmallestNormal) b = kSmallestNormal + 1;  // 0x40000000 - b stays below 1.0
    return std::bit_cast<float>(0x40000000u - b);
}

inline float fromIceTDepth(float icet) {
    if (!(icet < 1.0f)) return 0.0f;
    return std::bit_cast<float>(0x40000000u - std::bit_cast<std::uint32_t>(icet));
}

} // namespace glyphcast::dist
