// Copies the glyphs of a list whose particles are marked in the owner bitset (they own a pixel
// of the finished frame) into the occluder list: the next frame's pre-pass. With uRunnersUp, the
// others (drawn, or owners until this frame, but owning no pixel now: the glyphs next in depth)
// go to the runners-up list, as many as it holds: the next frame's hole fill (HoleFill).
// Compacted per subgroup with ballots, as in cull.comp (no barriers).
#extension GL_ARB_shader_ballot : require
#extension GL_ARB_gpu_shader_int64 : require
#include "ballot.glsl"
layout(local_size_x = 128) in;
layout(std430, binding = 1) readonly buffer OwnerBits { uint ownerBits[]; };
layout(std430, binding = 2) readonly buffer Glyphs { uint glyphs[]; };
layout(std430, binding = 3) writeonly buffer Occluders { uint occluders[]; };
layout(std430, binding = 4) buffer Command { uint vertexCount; uint instanceCount; uint firstVertex; uint baseInstance; };
layout(std430, binding = 5) writeonly buffer RunnersUp { uint runnersUp[]; };
layout(std430, binding = 6) buffer RunnersUpCommand { uint ruVertexCount; uint ruCount; uint ruFirstVertex; uint ruBaseInstance; };
uniform uint uCount;
uniform uint uFirst;  // first glyph of this dispatch (dispatches hold at most 65535 groups)
uniform uint uCapacity;  // of the occluder list (never reached by a frame's lists: a guard)
uniform bool uRunnersUp;
uniform uint uRunnersUpCapacity;

void main() {
    uint i = uFirst + gl_GlobalInvocationID.x;
    bool keep = false, other = false;
    if (i < uCount) {
        uint pid = glyphs[6u * i + 5u];
        keep = (ownerBits[pid >> 5u] & (1u << (pid & 31u))) != 0u;
        other = !keep && uRunnersUp;
    }
    bool leader = subgroupLeader();
    uint64_t kept = ballotARB(keep);
    uint count = lanesIn(kept);
    uint base = 0u;
    if (leader && count > 0u) base = atomicAdd(instanceCount, count);
    base = readFirstInvocationARB(base);
    uint keptSlot = base + lanesIn(kept & gl_SubGroupLtMaskARB);
    if (keep && keptSlot < uCapacity)
        for (uint w = 0u; w < 6u; ++w) occluders[6u * keptSlot + w] = glyphs[6u * i + w];
    uint64_t others = ballotARB(other);
    uint otherCount = lanesIn(others);
    uint otherBase = 0u;
    if (leader && otherCount > 0u) otherBase = atomicAdd(ruCount, otherCount);
    otherBase = readFirstInvocationARB(otherBase);
    uint slot = otherBase + lanesIn(others & gl_SubGroupLtMaskARB);
    if (other && slot < uRunnersUpCapacity)
        for (uint w = 0u; w < 6u; ++w) runnersUp[6u * slot + w] = glyphs[6u * i + w];
}
