// Copies the glyphs of a list whose particles are marked in the owner bitset (they own a pixel
// of the finished frame) into the occluder list: the next frame's pre-pass. Compacted per
// subgroup with ballots, as in cull.comp (no barriers).
#extension GL_ARB_shader_ballot : require
#extension GL_ARB_gpu_shader_int64 : require
layout(local_size_x = 128) in;
layout(std430, binding = 1) readonly buffer OwnerBits { uint ownerBits[]; };
layout(std430, binding = 2) readonly buffer Glyphs { uint glyphs[]; };
layout(std430, binding = 3) writeonly buffer Occluders { uint occluders[]; };
layout(std430, binding = 4) buffer Command { uint vertexCount; uint instanceCount; uint firstVertex; uint baseInstance; };
uniform uint uCount;
uniform uint uFirst;  // first glyph of this dispatch (dispatches hold at most 65535 groups)

uint lanesIn(uint64_t mask) {
    uvec2 m = unpackUint2x32(mask);
    return uint(bitCount(m.x) + bitCount(m.y));
}

void main() {
    uint i = uFirst + gl_GlobalInvocationID.x;
    bool keep = false;
    if (i < uCount) {
        uint pid = glyphs[6u * i + 5u];
        keep = (ownerBits[pid >> 5u] & (1u << (pid & 31u))) != 0u;
    }
    uint64_t kept = ballotARB(keep);
    uint count = lanesIn(kept);
    uvec2 awake = unpackUint2x32(ballotARB(true));
    bool leader = gl_SubGroupInvocationARB == uint(awake.x != 0u ? findLSB(awake.x) : 32 + findLSB(awake.y));
    uint base = 0u;
    if (leader && count > 0u) base = atomicAdd(instanceCount, count);
    base = readFirstInvocationARB(base);
    if (keep) {
        uint o = 6u * (base + lanesIn(kept & gl_SubGroupLtMaskARB));
        for (uint w = 0u; w < 6u; ++w) occluders[o + w] = glyphs[6u * i + w];
    }
}
