// Marks, in a bitset by particle index, the particles that own at least one pixel of the
// finished frame (the G-buffer's ids are particle index + 1).
layout(local_size_x = 16, local_size_y = 16) in;
layout(binding = 0) uniform usampler2D uIds;
layout(std430, binding = 1) buffer OwnerBits { uint ownerBits[]; };

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, textureSize(uIds, 0)))) return;
    uint id = texelFetch(uIds, p, 0).r;
    if (id != 0u) {
        uint pid = id - 1u;
        uint bit = 1u << (pid & 31u);
        // A glyph owns tens of pixels: read first and skip the atomic once its bit is set (a
        // stale read only costs the atomic). llvmpipe runs atomics lane by lane.
        if ((ownerBits[pid >> 5u] & bit) == 0u) atomicOr(ownerBits[pid >> 5u], bit);
    }
}
