// The hole fill (HoleFill): before cells and glyphs are tested, writes into HZB level 0 the
// exact depth of a set of spheres at the pixels where they are nearer than what is there.
// Nothing is drawn here: a sphere that fills a pixel is a current glyph, so it is never culled
// itself (its nearest depth is in front of its own depth, and its cell's box in front of that)
// and the glyph pass draws it; the HZB only ever holds depths that some drawn glyph reaches,
// which keeps culling exact. After a camera move, last frame's owners leave one-pixel gaps that
// show deeper layers of a crystal; unfilled, each gap lets every glyph behind it through.
//
// Two entry points from this file: by default a ParticleWalk over particle ranges (a first
// frame's nearest cells), skipping owners; with FILL_FROM_LIST, a glyph list (last frame's
// runners-up, or this frame's culled glyphs in the second round).
//
// Depths are written a hair farther than the ray cast's (a sphere shrunk by 1/4096 of its
// radius, then 4e-6 of the depth): a pixel is filled only where the glyph pass is sure to draw
// the sphere, at a depth never nearer than the one it draws. A splat fills its one pixel at its
// nearest depth (4e-6 farther); glyphs crossing the near plane fill nothing (they are drawn anyway).
#extension GL_ARB_shader_ballot : require
#extension GL_ARB_gpu_shader_int64 : require
#include "common.glsl"
#include "hzb.glsl"
#ifdef FILL_FROM_LIST
layout(local_size_x = 128) in;
layout(std430, binding = 1) readonly buffer Glyphs { uint glyphs[]; };  // 6 words a glyph: x, y, z, radius, colour, particle index
uniform uint uCount;
#include "ballot.glsl"
#else
#include "particle_walk.glsl"
#endif

// The same layout as a GlyphList's command (cull_blocks.comp counts hidden blocks there).
layout(std430, binding = 7) buffer FillStats {
    uint unused[4];
    uint fillers;        // glyphs that filled at least one pixel
    uint filledPixels;   // pixel writes
    uint culledHzb;      // behind the pre-pass (their blocks' boxes, or one by one)
    uint culledView;
    uint skippedOwners;
    uint culledBlocks;
    uint culledClip;     // blocks wholly outside the clip (cull_blocks.comp)
};
// HZB level 0 (the same buffer as hzb[] at binding 9), as bits: positive floats order as uints.
layout(std430, binding = 14) buffer HzbLevel0 { uint level0[]; };

uniform int uMaxFillPixels;  // glyphs with larger footprints fill nothing (few, and drawn anyway)

const float kShrink = 1.0 - 1.0 / 4096.0;
const float kFartherDepth = 1.0 - 4e-6;

// Fills with the sphere of scene-frame centre p and radius r; returns the pixels written.
// hidden: behind the HZB over its footprint (it cannot fill anything); outside: not on screen.
// What the clip removes fills nothing; a sphere it cuts open fills with its caps too.
uint fillSphere(vec3 p, float r, out bool hidden, out bool outside) {
    hidden = false;
    vec3 c = toView(p);
    Footprint f = glyphFootprint(c, r);
    outside = f.kind == kGlyphHidden;
    if (f.kind != kGlyphRayCast && f.kind != kGlyphSplat) return 0u;
    if (glyphClipped(p, r, f.kind)) return 0u;
    float nearest = reversedDepth(-c.z - r);
    int stride = uHzbSize[0].x;
    if (f.kind == kGlyphSplat) {
        // One pixel at the sphere's nearest depth: the one whose centre its quarter-pixel quad
        // holds, found as splats.comp finds it (tested equal to the rasteriser's).
        ivec2 pixel = ivec2(floor((f.lo * 0.5 + 0.5) * uViewport));
        uint at = uint(pixel.y * stride + pixel.x);
        float depth = nearest * kFartherDepth;
        hidden = !(depth > uintBitsToFloat(level0[at]));
        if (hidden) return 0u;
        atomicMax(level0[at], floatBitsToUint(depth));
        return 1u;
    }
    ivec4 rect = pixelRect(f.lo, f.hi);
    ivec2 extent = rect.zw - rect.xy + 1;
    if (extent.x * extent.y > uMaxFillPixels) return 0u;
    // Pixel centres strictly inside the glyph's quad (by 1/64 pixel), where the rasteriser is
    // sure to run its fragment.
    vec2 lo = (f.lo * 0.5 + 0.5) * uViewport + 1.0 / 64.0;
    vec2 hi = (f.hi * 0.5 + 0.5) * uViewport - 1.0 / 64.0;
    float shrunk = r * kShrink;
    uint writes = 0u;
    // By 2 x 2 texels of level 1 (the pre-pass's farthest there, never nearer than level 0 now):
    // most hold no gap, and one read skips four pixels.
    int coarse = uHzbMaxLevel >= 1 ? 1 : 0;
    ivec4 t = rect >> coarse;
    int coarseOffset = uHzbOffset[coarse], coarseStride = uHzbSize[coarse].x;
    hidden = true;
    for (int ty = t.y; ty <= t.w; ++ty) {
        int row = coarseOffset + ty * coarseStride;
        for (int tx = t.x; tx <= t.z; ++tx) {
            if (!(nearest > hzb[row + tx])) continue;
            hidden = false;
            ivec4 q = ivec4(max(ivec2(tx, ty) << coarse, rect.xy), min(((ivec2(tx, ty) + 1) << coarse) - 1, rect.zw));
            for (int y = q.y; y <= q.w; ++y) {
                for (int x = q.x; x <= q.z; ++x) {
                    vec2 centre = vec2(x, y) + 0.5;
                    if (any(lessThanEqual(centre, lo)) || any(greaterThanEqual(centre, hi))) continue;
                    uint at = uint(y * stride + x);
                    float before = uintBitsToFloat(level0[at]);
                    if (!(nearest > before)) continue;
                    vec3 dir = pixelRay(centre);
                    float tNear, tFar;
                    if (!intersectSphere(c, shrunk, dir, tNear, tFar)) continue;
                    // Cut open: where the glyph pass is sure to find the ray inside every
                    // plane too (by a margin), at the entry it finds (a cap's or the sphere's).
                    int inPlane, outPlane;
                    if (uClipCap && uClipCount > 0 && !(clipRay(dir, tNear, tFar, inPlane, outPlane) && tNear < tFar * (1.0 - 1e-5))) continue;
                    float w = tNear * -dir.z;
                    if (!(w > uNear)) continue;
                    float depth = reversedDepth(w) * kFartherDepth;
                    if (depth > before) {
                        atomicMax(level0[at], floatBitsToUint(depth));
                        ++writes;
                    }
                }
            }
        }
    }
    return writes;
}

void main() {
    bool leader = subgroupLeader();
    uint filledGlyphs = 0u, writes = 0u, hzbs = 0u, views = 0u, owners = 0u;
#ifdef FILL_FROM_LIST
    uint stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    uint rounds = (uCount + stride - 1u) / stride;  // the same for every lane, as ballots need
    for (uint k = 0u; k < rounds; ++k) {
        uint i = k * stride + gl_GlobalInvocationID.x;
        bool hidden = false, outside = false;
        uint written = 0u;
        if (i < uCount) {
            vec4 pr = uintBitsToFloat(uvec4(glyphs[6u * i], glyphs[6u * i + 1u], glyphs[6u * i + 2u], glyphs[6u * i + 3u]));
            written = fillSphere(pr.xyz, pr.w, hidden, outside);
        }
        bool owner = false;
#else
    uint lane = gl_LocalInvocationID.x;
    uvec2 items = myItems();
    for (uint k = items.x; k < items.y; ++k) {
        uvec4 item = work[listed[k]];
        bool inRange = lane < item.y;
        uint i = item.x + lane;
        bool owner = inRange && isOwner(uParticleBase + i);
        bool hidden = false, outside = false;
        uint written = 0u;
        if (inRange && !owner && !typeHidden(particleType(i))) written = fillSphere(particlePosition(i, item.z), particleRadius(i, particleType(i)), hidden, outside);
#endif
        writes += written;
        filledGlyphs += lanesIn(ballotARB(written > 0u));
        hzbs += lanesIn(ballotARB(hidden));
        views += lanesIn(ballotARB(outside));
        owners += lanesIn(ballotARB(owner));
    }
    // Per-lane pixel counts: one atomic a lane that wrote (rare next to the reads).
    if (writes > 0u) atomicAdd(filledPixels, writes);
    if (leader) {
        if (filledGlyphs > 0u) atomicAdd(fillers, filledGlyphs);
        if (hzbs > 0u) atomicAdd(culledHzb, hzbs);
        if (views > 0u) atomicAdd(culledView, views);
        if (owners > 0u) atomicAdd(skippedOwners, owners);
    }
}
