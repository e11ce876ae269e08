// Marks, in a bitset by grid block, the blocks of the occluder list's ray-cast glyphs (last
// frame's pixel owners larger than a splat): the next frame's hole fill (fill.comp) reads those
// blocks, which hold the glyphs just behind and beside the owners. A particle's block is found
// from its index: the last non-empty cell starting at or before it (binary search), then its
// run of 128 inside the cell.
#include "common.glsl"
layout(local_size_x = 128) in;
layout(std430, binding = 1) readonly buffer Glyphs { uint glyphs[]; };  // 6 words a glyph: x, y, z, radius, colour, particle index
layout(std430, binding = 2) readonly buffer CellStarts { uvec2 cellStarts[]; };  // (first particle, first block), by first particle
layout(std430, binding = 3) buffer BlockBits { uint blockBits[]; };
uniform uint uCount;
uniform uint uFirst;
uniform uint uCells;

void main() {
    uint i = uFirst + gl_GlobalInvocationID.x;
    if (i >= uCount) return;
    vec3 c = toView(uintBitsToFloat(uvec3(glyphs[6u * i], glyphs[6u * i + 1u], glyphs[6u * i + 2u])));
    if (glyphFootprint(c, uintBitsToFloat(glyphs[6u * i + 3u])).kind != kGlyphRayCast) return;
    uint pid = glyphs[6u * i + 5u];
    uint lo = 0u, hi = uCells;  // cellStarts[lo].x <= pid < cellStarts[hi].x
    while (hi - lo > 1u) {
        uint mid = (lo + hi) >> 1u;
        if (cellStarts[mid].x <= pid) lo = mid;
        else hi = mid;
    }
    uint block = cellStarts[lo].y + (pid - cellStarts[lo].x) / 128u;
    uint bit = 1u << (block & 31u);
    if ((blockBits[block >> 5u] & bit) == 0u) atomicOr(blockBits[block >> 5u], bit);
}
