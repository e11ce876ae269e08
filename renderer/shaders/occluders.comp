// Copies the glyphs of a list whose particles are marked in the owner bitset (they own a pixel
// of the finished frame) into the occluder list: the next frame's pre-pass.
layout(local_size_x = 128) in;
layout(std430, binding = 1) readonly buffer OwnerBits { uint ownerBits[]; };
layout(std430, binding = 2) readonly buffer Glyphs { uint glyphs[]; };
layout(std430, binding = 3) writeonly buffer Occluders { uint occluders[]; };
layout(std430, binding = 4) buffer Command { uint vertexCount; uint instanceCount; uint firstVertex; uint baseInstance; };
uniform uint uCount;
uniform uint uFirst;  // first glyph of this dispatch (dispatches hold at most 65535 groups)

shared uint sKept, sBase;

void main() {
    uint i = uFirst + gl_GlobalInvocationID.x;
    uint lane = gl_LocalInvocationID.x;
    if (lane == 0u) sKept = 0u;
    barrier();
    bool keep = false;
    if (i < uCount) {
        uint pid = glyphs[6u * i + 5u];
        keep = (ownerBits[pid >> 5u] & (1u << (pid & 31u))) != 0u;
    }
    uint slot = 0u;
    if (keep) slot = atomicAdd(sKept, 1u);
    barrier();
    if (lane == 0u) sBase = atomicAdd(instanceCount, sKept);
    barrier();
    if (keep)
        for (uint w = 0u; w < 6u; ++w) occluders[6u * (sBase + slot) + w] = glyphs[6u * i + w];
}
