// Per-glyph stage: reads the particles of the work items cull_blocks.comp listed (each a run of
// at most 128 particles of one block whose box may show), resolves radius and colour, drops
// glyphs behind the near plane or off screen (uTestView) and glyphs whose nearest depth is
// behind the HZB (uTestHzb), and appends the rest to a compact glyph list: 6 words each (x, y,
// z, radius, RGBA8, particle index), counted in the instanceCount of the indirect draw command
// that draws them. With uSkipOwners, particles marked in the owner bitset (last frame's pixel
// owners, drawn already this frame) are skipped.
//
// A workgroup takes listed items in turn (item k, k + the number of workgroups, ...): on
// llvmpipe a workgroup costs about 4.5 us before it does anything, more than most items' work.
// Compaction is per subgroup with ARB_shader_ballot: a lane's slot is the number of kept lanes
// below it, and one lane a subgroup takes the subgroup's room with one global atomic. No shared
// memory and no barrier: on llvmpipe a barrier switches all of a workgroup's coroutines.
#extension GL_ARB_shader_ballot : require
#extension GL_ARB_gpu_shader_int64 : require
#include "common.glsl"
#include "hzb.glsl"

layout(local_size_x = 128) in;

layout(std140, binding = 0) uniform TypeTable { vec4 typeColourRadius[256]; };
// float x, y, z a particle; or, with uQuantized, 16-bit x, y, z (3 halfwords, packed two a word)
// on the lattice of the particle's block: position = lo + offset * step, exact in float.
layout(std430, binding = 1) readonly buffer Positions { uint positionWords[]; };
layout(std430, binding = 2) readonly buffer TypeIds { uint typeWords[]; };
layout(std430, binding = 3) readonly buffer Radii { float radii[]; };
layout(std430, binding = 4) readonly buffer Colours { uint colours[]; };
layout(std430, binding = 5) readonly buffer Scalars { float scalars[]; };
layout(std430, binding = 6) readonly buffer Work { uvec4 work[]; };  // (first particle in the chunk, count, block, 0)
layout(std430, binding = 7) buffer Command {
    uint vertexCount;
    uint instanceCount;
    uint firstVertex;
    uint baseInstance;
    uint rayCast;
    uint splatted;
    uint culledHzb;
    uint culledView;
    uint skippedOwners;
    uint culledBlocks;  // of culledHzb, the particles of whole hidden blocks
};
layout(std430, binding = 8) writeonly buffer Glyphs { uint glyphs[]; };
layout(std430, binding = 11) readonly buffer OwnerBits { uint ownerBits[]; };  // by particle index
layout(std430, binding = 12) readonly buffer Lattices { float lattices[]; };  // by block: lo.xyz, step.xyz
layout(std430, binding = 13) readonly buffer Listed { uint listedCount; uint listed[]; };  // indices into work[]

// Offsets of particle 0 of this chunk in each bound range (ranges start at aligned offsets).
uniform uint uPositionShift;  // floats, or halfwords when quantized
uniform uint uTypeShift;      // bytes
uniform uint uRadiusShift;    // floats
uniform uint uColourShift;    // words
uniform uint uScalarShift;    // floats
uniform bool uHasTypes, uHasRadii, uHasColours, uColourByScalar;
uniform vec2 uScalarRange;
uniform bool uTestView;
uniform bool uTestHzb;
uniform uint uParticleBase;  // particle index of the chunk's particle 0
uniform bool uSkipOwners;
uniform bool uQuantized;
uniform uint uListedMax;  // the chunk's work items: the list can hold no more (a guard, not a limit)

uint halfword(uint h) { return (positionWords[h >> 1u] >> ((h & 1u) * 16u)) & 0xffffu; }

vec3 particlePosition(uint i, uint block) {
    if (uQuantized) {
        uint h = uPositionShift + 3u * i;
        vec3 lo = vec3(lattices[6u * block], lattices[6u * block + 1u], lattices[6u * block + 2u]);
        vec3 step = vec3(lattices[6u * block + 3u], lattices[6u * block + 4u], lattices[6u * block + 5u]);
        return lo + vec3(uvec3(halfword(h), halfword(h + 1u), halfword(h + 2u))) * step;
    }
    uint w = uPositionShift + 3u * i;
    return uintBitsToFloat(uvec3(positionWords[w], positionWords[w + 1u], positionWords[w + 2u]));
}

uint lanesIn(uint64_t mask) {
    uvec2 m = unpackUint2x32(mask);
    return uint(bitCount(m.x) + bitCount(m.y));
}

void main() {
    uvec2 awake = unpackUint2x32(ballotARB(true));
    bool leader = gl_SubGroupInvocationARB == uint(awake.x != 0u ? findLSB(awake.x) : 32 + findLSB(awake.y));
    uint lane = gl_LocalInvocationID.x;
    uint rayCasts = 0u, splats = 0u, hzbs = 0u, views = 0u, owners = 0u;  // this subgroup's, summed by the leader
    // The same k for the whole workgroup: every lane of a subgroup runs the same code, as ballots need.
    uint listedHere = min(listedCount, uListedMax);
    for (uint k = gl_WorkGroupID.x; k < listedHere; k += gl_NumWorkGroups.x) {
        uvec4 item = work[listed[k]];
        bool inRange = lane < item.y;
        uint i = item.x + lane;
        uint pid = uParticleBase + i;
        bool owner = inRange && uSkipOwners && (ownerBits[pid >> 5u] & (1u << (pid & 31u))) != 0u;
        bool keep = false, viewCulled = false, hzbCulled = false;
        vec4 pr = vec4(0.0);
        uint packedColour = 0u;
        int kind = kGlyphHidden;
        if (inRange && !owner) {
            vec3 p = particlePosition(i, item.z);
            uint type = 0u;
            if (uHasTypes) {
                uint b = uTypeShift + i;
                type = (typeWords[b >> 2u] >> ((b & 3u) * 8u)) & 0xffu;
            }
            vec4 td = typeColourRadius[type];
            float r = uHasRadii ? radii[uRadiusShift + i] : td.w;
            vec3 colour = uHasColours ? unpackUnorm4x8(colours[uColourShift + i]).rgb : td.rgb;
            if (uColourByScalar) {
                float s = scalars[uScalarShift + i];
                float range = uScalarRange.y - uScalarRange.x;
                colour = isnan(s) ? vec3(0.5) : viridis(range > 0.0 ? clamp((s - uScalarRange.x) / range, 0.0, 1.0) : 0.5);
            }
            vec3 c = toView(p);
            Footprint f = glyphFootprint(c, r);
            kind = f.kind;
            if (uTestView && f.kind == kGlyphHidden) {
                viewCulled = true;
            } else if (uTestHzb && (f.kind == kGlyphRayCast || f.kind == kGlyphSplat)) {
                float nearest = reversedDepth(-c.z - r);
                ivec4 rect = pixelRect(f.lo, f.hi);
                // The vertex shader may round a splat's centre into a neighbouring pixel.
                if (f.kind == kGlyphSplat) rect = clamp(rect + ivec4(-1, -1, 1, 1), ivec4(0), ivec4(ivec2(uViewport) - 1, ivec2(uViewport) - 1));
                hzbCulled = nearest < hzbFarthestFine(rect, 4);
            }
            keep = !viewCulled && !hzbCulled;
            pr = vec4(p, r);
            packedColour = packUnorm4x8(vec4(colour, 1.0));
        }

        uint64_t kept = ballotARB(keep);
        uint count = lanesIn(kept);
        uint base = 0u;
        if (leader && count > 0u) base = atomicAdd(instanceCount, count);
        base = readFirstInvocationARB(base);
        if (keep) {
            uint o = 6u * (base + lanesIn(kept & gl_SubGroupLtMaskARB));
            glyphs[o] = floatBitsToUint(pr.x);
            glyphs[o + 1u] = floatBitsToUint(pr.y);
            glyphs[o + 2u] = floatBitsToUint(pr.z);
            glyphs[o + 3u] = floatBitsToUint(pr.w);
            glyphs[o + 4u] = packedColour;
            glyphs[o + 5u] = pid;
        }
        splats += lanesIn(ballotARB(keep && kind == kGlyphSplat));
        rayCasts += lanesIn(ballotARB(keep && kind != kGlyphSplat && kind != kGlyphHidden));
        hzbs += lanesIn(ballotARB(hzbCulled));
        views += lanesIn(ballotARB(viewCulled));
        owners += lanesIn(ballotARB(owner));
    }
    if (leader) {
        if (rayCasts > 0u) atomicAdd(rayCast, rayCasts);
        if (splats > 0u) atomicAdd(splatted, splats);
        if (hzbs > 0u) atomicAdd(culledHzb, hzbs);
        if (views > 0u) atomicAdd(culledView, views);
        if (owners > 0u) atomicAdd(skippedOwners, owners);
    }
}
