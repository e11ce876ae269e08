// The block half of the per-glyph stage: one invocation per work item (a run of at most 128
// particles of one block) tests the block's box against the HZB and appends the items whose
// block may show (and that the clip keeps) to a compact list, which the culling pass (cull.comp) then walks. A hidden
// block's particles count as culled by the HZB. Without uTestHzb every item is listed.
//
// A pass of its own because on llvmpipe a workgroup costs about 4.5 us before it does anything
// (measured: an empty 128-wide culling workgroup), so the culling pass runs few workgroups that
// loop over the listed items instead of one workgroup an item.
#extension GL_ARB_shader_ballot : require
#extension GL_ARB_gpu_shader_int64 : require
#include "common.glsl"
#include "hzb.glsl"
#include "ballot.glsl"

layout(local_size_x = 64) in;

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
    uint culledClip;    // removed by the clip: particles of blocks wholly outside, and glyphs
};
layout(std430, binding = 10) readonly buffer Blocks { float blocks[]; };  // lo.xyz, hi.xyz
layout(std430, binding = 13) buffer Listed { uint listedCount; uint listed[]; };  // indices into work[]

uniform uint uItemBegin;  // this chunk's items: [uItemBegin, uItemBegin + uItemCount)
uniform uint uItemCount;
uniform bool uTestHzb;
uniform float uBoxGrow;  // block boxes grow by this: the frame's radii outgrow those they were fitted to


// Whether a block's box (which holds all its spheres) is entirely behind the HZB.
bool blockHidden(uint block) {
    vec3 lo = vec3(blocks[6u * block], blocks[6u * block + 1u], blocks[6u * block + 2u]) - uBoxGrow;
    vec3 hi = vec3(blocks[6u * block + 3u], blocks[6u * block + 4u], blocks[6u * block + 5u]) + uBoxGrow;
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
    // Up to 8 x 8 texels of the finest level that fits: on the 4.5M fcc orbit, 4 x 4 culled
    // 332k particles in whole blocks, 8 x 8 457k, 16 x 16 503k, for a block test that costs
    // little next to the per-glyph one it saves (docs/RENDERING.md).
    return reversedDepth(wMin) < hzbFarthestFine(pixelRect(ndcLo, ndcHi), 8);
}

// Whether a block's box lies wholly outside a clip plane: none of its spheres is kept (its
// centres lie inside the box, and with caps its spheres do too).
bool blockClipped(uint block) {
    vec3 lo = vec3(blocks[6u * block], blocks[6u * block + 1u], blocks[6u * block + 2u]) - uBoxGrow;
    vec3 hi = vec3(blocks[6u * block + 3u], blocks[6u * block + 4u], blocks[6u * block + 5u]) + uBoxGrow;
    for (int k = 0; k < uClipCount; ++k) {
        vec3 n = uClipScene[k].xyz;
        vec3 nearest = mix(hi, lo, greaterThanEqual(n, vec3(0.0)));
        // A margin for the rounding of the dot product next to glyphClipped's own.
        float margin = 1e-5 * (abs(uClipScene[k].w) + dot(abs(n), max(abs(lo), abs(hi))));
        if (dot(n, nearest) > uClipScene[k].w + margin) return true;
    }
    return false;
}

void main() {
    uint k = gl_GlobalInvocationID.x;
    bool inRange = k < uItemCount;
    uvec4 item = inRange ? work[uItemBegin + k] : uvec4(0u);
    bool clipped = inRange && uClipCount > 0 && blockClipped(item.z);
    bool hidden = inRange && !clipped && uTestHzb && blockHidden(item.z);
    bool listedHere = inRange && !hidden && !clipped;
    uint64_t mask = ballotARB(listedHere);
    bool leader = subgroupLeader();
    uint count = lanesIn(mask);
    uint base = 0u;
    if (leader && count > 0u) base = atomicAdd(listedCount, count);
    base = readFirstInvocationARB(base);
    if (listedHere) listed[base + lanesIn(mask & gl_SubGroupLtMaskARB)] = uItemBegin + k;
    if (hidden) {
        atomicAdd(culledHzb, item.y);
        atomicAdd(culledBlocks, item.y);
    }
    if (clipped) atomicAdd(culledClip, item.y);
}
