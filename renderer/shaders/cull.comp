// Per-glyph stage: reads the particles of the visible cells (one work item = a run of one
// cell's particles), resolves radius and colour, drops glyphs behind the near plane or off
// screen (uTestView) and glyphs whose nearest depth is behind the HZB (uTestHzb), and appends
// the rest to a compact glyph list: 6 words each (x, y, z, radius, RGBA8, particle index),
// counted in the instanceCount of the indirect draw command that draws them. With uSkipOwners,
// particles marked in the owner bitset (last frame's pixel owners, drawn already this frame)
// are skipped. One global atomic a workgroup.
#include "common.glsl"
#include "hzb.glsl"

layout(local_size_x = 128) in;

layout(std140, binding = 0) uniform TypeTable { vec4 typeColourRadius[256]; };
layout(std430, binding = 1) readonly buffer Positions { float positions[]; };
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

// Offsets of particle 0 of this chunk in each bound range (ranges start at aligned offsets).
uniform uint uPositionShift;  // floats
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

shared uint sKept, sBase, sRayCast, sSplat, sHzb, sView, sOwners;
shared bool sBlockHidden;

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
    for (uint k0 = 0u; k0 < item.y; k0 += gl_WorkGroupSize.x) {
        if (lane == 0u) sKept = 0u;
        barrier();
        uint k = k0 + lane;
        bool keep = false;
        vec4 pr = vec4(0.0);
        uint packedColour = 0u;
        uint pid = uParticleBase + item.x + k;
        bool owner = k < item.y && uSkipOwners && (ownerBits[pid >> 5u] & (1u << (pid & 31u))) != 0u;
        if (owner) atomicAdd(sOwners, 1u);
        if (k < item.y && !owner) {
            uint i = item.x + k;
            vec3 p = vec3(positions[uPositionShift + 3u * i], positions[uPositionShift + 3u * i + 1u], positions[uPositionShift + 3u * i + 2u]);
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
            keep = true;
            vec3 c = toView(p);
            Footprint f = glyphFootprint(c, r);
            if (uTestView && f.kind == kGlyphHidden) {
                keep = false;
                atomicAdd(sView, 1u);
            } else if (uTestHzb && (f.kind == kGlyphRayCast || f.kind == kGlyphSplat)) {
                float nearest = reversedDepth(-c.z - r);
                ivec4 rect = pixelRect(f.lo, f.hi);
                // The vertex shader may round a splat's centre into a neighbouring pixel.
                if (f.kind == kGlyphSplat) rect = clamp(rect + ivec4(-1, -1, 1, 1), ivec4(0), ivec4(ivec2(uViewport) - 1, ivec2(uViewport) - 1));
                if (nearest < hzbFarthestFine(rect, 4)) {
                    keep = false;
                    atomicAdd(sHzb, 1u);
                }
            }
            if (keep) {
                if (f.kind == kGlyphSplat) atomicAdd(sSplat, 1u);
                else if (f.kind != kGlyphHidden) atomicAdd(sRayCast, 1u);
            }
            pr = vec4(p, r);
            packedColour = packUnorm4x8(vec4(colour, 1.0));
        }
        uint slot = 0u;
        if (keep) slot = atomicAdd(sKept, 1u);
        memoryBarrierShared();
        barrier();
        if (lane == 0u) sBase = atomicAdd(instanceCount, sKept);
        memoryBarrierShared();
        barrier();
        if (keep) {
            uint o = 6u * (sBase + slot);
            glyphs[o] = floatBitsToUint(pr.x);
            glyphs[o + 1u] = floatBitsToUint(pr.y);
            glyphs[o + 2u] = floatBitsToUint(pr.z);
            glyphs[o + 3u] = floatBitsToUint(pr.w);
            glyphs[o + 4u] = packedColour;
            glyphs[o + 5u] = pid;
        }
    }
    barrier();
    if (lane == 0u) {
        atomicAdd(rayCast, sRayCast);
        atomicAdd(splatted, sSplat);
        atomicAdd(culledHzb, sHzb);
        atomicAdd(culledView, sView);
        atomicAdd(skippedOwners, sOwners);
    }
}
