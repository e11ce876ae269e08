// Per-glyph stage: reads the particles of the work items cull_blocks.comp listed (each a run of
// at most 128 particles of one block whose box may show), resolves radius and colour, drops
// glyphs behind the near plane or off screen (uTestView) and glyphs whose nearest depth is
// behind the HZB (uTestHzb), drops glyphs the clip removes (glyphClipped), and appends the rest to a compact glyph list: 6 words each (x, y,
// z, radius, RGBA8, particle index), counted in the instanceCount of the indirect draw command
// that draws them. With uSkipOwners, particles marked in the owner bitset (last frame's pixel
// owners, drawn already this frame) are skipped (with uOwnersOnly, the others). particle_walk.glsl
// says how items are walked.
//
// Compaction is per subgroup with ARB_shader_ballot: a lane's slot is the number of kept lanes
// below it, and one lane a subgroup takes the subgroup's room with one global atomic. No shared
// memory and no barrier: on llvmpipe a barrier switches all of a workgroup's coroutines.
#extension GL_ARB_shader_ballot : require
#extension GL_ARB_gpu_shader_int64 : require
#include "common.glsl"
#include "hzb.glsl"
#include "particle_walk.glsl"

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
layout(std430, binding = 8) writeonly buffer Glyphs { uint glyphs[]; };
// Near misses: glyphs the HZB culled that would pass with their nearest point a little nearer
// (uNearMissRadii radii): the glyphs just behind this frame's surface, which a small camera move
// shows through new gaps. As many as the list holds; the next frame's hole fill reads them.
layout(std430, binding = 15) buffer NearMissCommand { uint nmVertexCount; uint nearMissCount; uint nmFirstVertex; uint nmBaseInstance; };
layout(std430, binding = 14) writeonly buffer NearMisses { uint nearMisses[]; };

uniform bool uTestView;
uniform bool uTestHzb;
// Only the particles marked in the owner bitset (the others skipped): a list of given particles
// resolved into glyphs (FrameRenderer, owners carried from another timestep's scene).
uniform bool uOwnersOnly;
uniform float uNearMissRadii;  // 0: none recorded
uniform uint uNearMissCapacity;
uniform uint uCapacity;  // glyphs the list holds: beyond, they are counted but not written (the caller re-runs in batches)

void main() {
    bool leader = subgroupLeader();
    uint lane = gl_LocalInvocationID.x;
    uint rayCasts = 0u, splats = 0u, hzbs = 0u, views = 0u, owners = 0u, clips = 0u;  // this subgroup's, summed by the leader
    uvec2 items = myItems();
    for (uint k = items.x; k < items.y; ++k) {
        uvec4 item = work[listed[k]];
        bool inRange = lane < item.y;
        uint i = item.x + lane;
        uint pid = uParticleBase + i;
        bool owner = inRange && (isOwner(pid) != uOwnersOnly);
        bool keep = false, viewCulled = false, hzbCulled = false, nearMiss = false, clipped = false;
        vec4 pr = vec4(0.0);
        uint packedColour = 0u;
        int kind = kGlyphHidden;
        uint type = inRange ? particleType(i) : 0u;
        if (inRange && !owner && !typeHidden(type)) {
            vec3 p = particlePosition(i, item.z);
            float r = particleRadius(i, type);
            vec3 c = toView(p);
            Footprint f = glyphFootprint(c, r);
            kind = f.kind;
            if (glyphClipped(p, r, f.kind)) {
                clipped = true;
            } else if (uTestView && f.kind == kGlyphHidden) {
                viewCulled = true;
            } else if (uTestHzb && (f.kind == kGlyphRayCast || f.kind == kGlyphSplat)) {
                float nearest = reversedDepth(-c.z - r);
                ivec4 rect = pixelRect(f.lo, f.hi);
                // The vertex shader may round a splat's centre into a neighbouring pixel.
                if (f.kind == kGlyphSplat) rect = clamp(rect + ivec4(-1, -1, 1, 1), ivec4(0), ivec4(ivec2(uViewport) - 1, ivec2(uViewport) - 1));
                float farthest = hzbFarthestFine(rect, 4);
                hzbCulled = nearest < farthest;
                nearMiss = hzbCulled && uNearMissRadii > 0.0 && (f.kind == kGlyphRayCast || f.kind == kGlyphSplat) && reversedDepth(-c.z - r * (1.0 + uNearMissRadii)) >= farthest;
            }
            keep = !clipped && !viewCulled && !hzbCulled;
            pr = vec4(p, r);
            // Resolved for the glyphs kept only (and the near misses, which the fill reads, do
            // not need it): most candidates are culled.
            if (keep || nearMiss) packedColour = particleWord(i, type);
        }

        uint64_t kept = ballotARB(keep);
        uint count = lanesIn(kept);
        uint base = 0u;
        if (leader && count > 0u) base = atomicAdd(instanceCount, count);
        base = readFirstInvocationARB(base);
        uint slot = base + lanesIn(kept & gl_SubGroupLtMaskARB);
        if (keep && slot < uCapacity) {
            uint o = 6u * slot;
            glyphs[o] = floatBitsToUint(pr.x);
            glyphs[o + 1u] = floatBitsToUint(pr.y);
            glyphs[o + 2u] = floatBitsToUint(pr.z);
            glyphs[o + 3u] = floatBitsToUint(pr.w);
            glyphs[o + 4u] = packedColour;
            glyphs[o + 5u] = pid;
        }
        uint64_t missed = ballotARB(nearMiss);
        uint missCount = lanesIn(missed);
        uint missBase = 0u;
        if (leader && missCount > 0u) missBase = atomicAdd(nearMissCount, missCount);
        missBase = readFirstInvocationARB(missBase) + lanesIn(missed & gl_SubGroupLtMaskARB);
        if (nearMiss && missBase < uNearMissCapacity) {
            uint o = 6u * missBase;
            nearMisses[o] = floatBitsToUint(pr.x);
            nearMisses[o + 1u] = floatBitsToUint(pr.y);
            nearMisses[o + 2u] = floatBitsToUint(pr.z);
            nearMisses[o + 3u] = floatBitsToUint(pr.w);
            nearMisses[o + 4u] = packedColour;
            nearMisses[o + 5u] = pid;
        }
        splats += lanesIn(ballotARB(keep && kind == kGlyphSplat));
        rayCasts += lanesIn(ballotARB(keep && kind != kGlyphSplat && kind != kGlyphHidden));
        hzbs += lanesIn(ballotARB(hzbCulled));
        views += lanesIn(ballotARB(viewCulled));
        owners += lanesIn(ballotARB(owner));
        clips += lanesIn(ballotARB(clipped));
    }
    if (leader) {
        if (rayCasts > 0u) atomicAdd(rayCast, rayCasts);
        if (splats > 0u) atomicAdd(splatted, splats);
        if (hzbs > 0u) atomicAdd(culledHzb, hzbs);
        if (views > 0u) atomicAdd(culledView, views);
        if (owners > 0u) atomicAdd(skippedOwners, owners);
        if (clips > 0u) atomicAdd(culledClip, clips);
    }
}
