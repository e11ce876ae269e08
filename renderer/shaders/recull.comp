// The second culling round (GlyphCulling::recull): re-tests the glyphs of a list against the
// HZB, now filled with those glyphs' own depths (HoleFill), and compacts the survivors into
// another list. When a camera move opens more of the surface than last frame's runners-up
// cover (a new face comes into view, a jump), the first round lets every glyph behind the
// gaps through; its own front glyphs then fill the gaps, and this round drops the rest.
#extension GL_ARB_shader_ballot : require
#extension GL_ARB_gpu_shader_int64 : require
#include "common.glsl"
#include "hzb.glsl"
#include "ballot.glsl"
layout(local_size_x = 128) in;
layout(std430, binding = 1) readonly buffer Glyphs { uint glyphs[]; };  // 6 words a glyph
layout(std430, binding = 3) writeonly buffer Kept { uint kept[]; };
layout(std430, binding = 4) buffer Command {  // a GlyphCommand
    uint vertexCount;
    uint instanceCount;
    uint firstVertex;
    uint baseInstance;
    uint rayCast;
    uint splatted;
    uint culledHzb;
};
// Near misses, as in cull.comp: the glyphs just behind the surface, for the next frame's hole fill.
layout(std430, binding = 15) buffer NearMissCommand { uint nmVertexCount; uint nearMissCount; uint nmFirstVertex; uint nmBaseInstance; };
layout(std430, binding = 14) writeonly buffer NearMisses { uint nearMisses[]; };
uniform uint uCount;
uniform uint uFirst;  // first glyph of this dispatch (dispatches hold at most 65535 groups)
uniform float uNearMissRadii;  // 0: none recorded
uniform uint uNearMissCapacity;

void main() {
    uint i = uFirst + gl_GlobalInvocationID.x;
    bool keep = false, hzbCulled = false, nearMiss = false;
    int kind = kGlyphHidden;
    if (i < uCount) {
        vec4 pr = uintBitsToFloat(uvec4(glyphs[6u * i], glyphs[6u * i + 1u], glyphs[6u * i + 2u], glyphs[6u * i + 3u]));
        vec3 c = toView(pr.xyz);
        Footprint f = glyphFootprint(c, pr.w);
        kind = f.kind;
        if (f.kind == kGlyphRayCast || f.kind == kGlyphSplat) {
            ivec4 rect = pixelRect(f.lo, f.hi);
            if (f.kind == kGlyphSplat) rect = clamp(rect + ivec4(-1, -1, 1, 1), ivec4(0), ivec4(ivec2(uViewport) - 1, ivec2(uViewport) - 1));
            float farthest = hzbFarthestFine(rect, 4);
            float nearest = reversedDepth(-c.z - pr.w);
            hzbCulled = nearest < farthest || (f.kind == kGlyphRayCast && hiddenAtItsPixels(c, pr.w, f.lo, f.hi, nearest));
            nearMiss = hzbCulled && uNearMissRadii > 0.0 && (f.kind == kGlyphRayCast || f.kind == kGlyphSplat) && reversedDepth(-c.z - pr.w * (1.0 + uNearMissRadii)) >= farthest;
        }
        keep = !hzbCulled;
    }
    bool leader = subgroupLeader();
    uint64_t mask = ballotARB(keep);
    uint count = lanesIn(mask);
    uint base = 0u;
    if (leader && count > 0u) base = atomicAdd(instanceCount, count);
    base = readFirstInvocationARB(base);
    if (keep) {
        uint o = 6u * (base + lanesIn(mask & gl_SubGroupLtMaskARB));
        for (uint w = 0u; w < 6u; ++w) kept[o + w] = glyphs[6u * i + w];
    }
    uint64_t missed = ballotARB(nearMiss);
    uint missCount = lanesIn(missed);
    uint missBase = 0u;
    if (leader && missCount > 0u) missBase = atomicAdd(nearMissCount, missCount);
    missBase = readFirstInvocationARB(missBase) + lanesIn(missed & gl_SubGroupLtMaskARB);
    if (nearMiss && missBase < uNearMissCapacity)
        for (uint w = 0u; w < 6u; ++w) nearMisses[6u * missBase + w] = glyphs[6u * i + w];
    uint splats = lanesIn(ballotARB(keep && kind == kGlyphSplat));
    uint rays = lanesIn(ballotARB(keep && kind != kGlyphSplat));
    uint hzbs = lanesIn(ballotARB(hzbCulled));
    if (leader) {
        if (rays > 0u) atomicAdd(rayCast, rays);
        if (splats > 0u) atomicAdd(splatted, splats);
        if (hzbs > 0u) atomicAdd(culledHzb, hzbs);
    }
}
