// Per-glyph stage: reads the particles of the visible cells (one workgroup = one work item, a
// run of at most 128 particles of one block), resolves radius and colour, drops glyphs behind
// the near plane or off screen (uTestView) and glyphs whose nearest depth is behind the HZB
// (uTestHzb), and appends the rest to a compact glyph list: 6 words each (x, y, z, radius,
// RGBA8, particle index), counted in the instanceCount of the indirect draw command that draws
// them. With uSkipOwners, particles marked in the owner bitset (last frame's pixel owners, drawn
// already this frame) are skipped.
//
// Compaction is per subgroup with ARB_shader_ballot: a lane's slot is the number of kept lanes
// below it, and one lane a subgroup takes the subgroup's room with one global atomic. There are
// two barriers a workgroup (the shared block test, the statistics), not five: on llvmpipe a
// workgroup is a set of coroutines, one per SIMD vector, and every barrier switches all of them.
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
};
layout(std430, binding = 8) writeonly buffer Glyphs { uint glyphs[]; };
layout(std430, binding = 10) readonly buffer Blocks { float blocks[]; };  // world lo.xyz, hi.xyz
layout(std430, binding = 11) readonly buffer OwnerBits { uint ownerBits[]; };  // by particle index
layout(std430, binding = 12) readonly buffer Lattices { float lattices[]; };  // by block: lo.xyz, step.xyz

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
uniform uint uWorkOffset;  // first work item of this dispatch
uniform uint uParticleBase;  // particle index of the chunk's particle 0
uniform bool uSkipOwners;
uniform bool uQuantized;

shared uint sRayCast, sSplat, sHzb, sView, sOwners;
shared bool sBlockHidden;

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

// Whether a block's box (which holds all its spheres) is entirely behind the HZB.
bool blockHidden(uint block) {
    vec3 lo = vec3(blocks[6u * block], blocks[6u * block + 1u], blocks[6u * block + 2u]);
    vec3 hi = vec3(blocks[6u * block + 3u], blocks[6u * block + 4u], blocks[6u * block + 5u]);
    vec2 ndcLo = vec2(1e30), ndcHi = vec2(-1e30);
    float wMin = 1e30;
    for (int k = 0; k < 8; ++k) {
        vec3 c = toView(mix(lo, hi, vec3(k & 1, (k >> 1) & 1, (k >> 2) & 1)));
        float w = -c.z;
        if (w <= uNear) return false;  // reaches the near plane: test its glyphs one by one
        wMin = min(wMin, w);
        vec2 ndc = c.xy / w * uProjScale;
        ndcLo = min(ndcLo, ndc);
        ndcHi = max(ndcHi, ndc);
    }
    if (any(greaterThan(ndcLo, vec2(1.0))) || any(lessThan(ndcHi, vec2(-1.0)))) return false;  // left to the view test
    return reversedDepth(wMin) < hzbFarthestFine(pixelRect(ndcLo, ndcHi), 4);
}

void main() {
    uvec4 item = work[uWorkOffset + gl_WorkGroupID.x];
    uint lane = gl_LocalInvocationID.x;
    if (lane == 0u) {
        sRayCast = 0u; sSplat = 0u; sHzb = 0u; sView = 0u; sOwners = 0u;
        sBlockHidden = uTestHzb && blockHidden(item.z);
    }
    memoryBarrierShared();
    barrier();
    if (sBlockHidden) {  // the same for the whole workgroup
        if (lane == 0u) atomicAdd(culledHzb, item.y);
        return;
    }
    // From here on every lane of a subgroup runs the same code (no early return), as ballots need.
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
    uvec2 awake = unpackUint2x32(ballotARB(true));
    bool leader = gl_SubGroupInvocationARB == uint(awake.x != 0u ? findLSB(awake.x) : 32 + findLSB(awake.y));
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
    uint splats = lanesIn(ballotARB(keep && kind == kGlyphSplat));
    uint rayCasts = lanesIn(ballotARB(keep && kind != kGlyphSplat && kind != kGlyphHidden));
    uint hzbs = lanesIn(ballotARB(hzbCulled));
    uint views = lanesIn(ballotARB(viewCulled));
    uint owners = lanesIn(ballotARB(owner));
    if (leader) {
        if (rayCasts > 0u) atomicAdd(sRayCast, rayCasts);
        if (splats > 0u) atomicAdd(sSplat, splats);
        if (hzbs > 0u) atomicAdd(sHzb, hzbs);
        if (views > 0u) atomicAdd(sView, views);
        if (owners > 0u) atomicAdd(sOwners, owners);
    }
    memoryBarrierShared();
    barrier();
    if (lane == 0u) {
        if (sRayCast > 0u) atomicAdd(rayCast, sRayCast);
        if (sSplat > 0u) atomicAdd(splatted, sSplat);
        if (sHzb > 0u) atomicAdd(culledHzb, sHzb);
        if (sView > 0u) atomicAdd(culledView, sView);
        if (sOwners > 0u) atomicAdd(skippedOwners, sOwners);
    }
}
