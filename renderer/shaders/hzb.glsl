// Reading the HZB: a mip pyramid of the pre-pass depth whose level 0 is padded to a power of
// two (padding = 0, "infinitely far", occludes nothing); each texel holds the farthest (least,
// reversed) depth of the pixels it covers. The levels are packed into one storage buffer, not a
// mipmapped texture: llvmpipe's texelFetch takes one LOD per SIMD vector in compute shaders,
// so lanes asking for different levels read wrong texels (found by CullingGLTest).
layout(std430, binding = 9) readonly buffer Hzb { float hzb[]; };
uniform int uHzbMaxLevel;
uniform int uHzbOffset[16];    // first texel of each level in hzb[]
uniform ivec2 uHzbSize[16];    // texels per level

// The pixels whose centres a footprint (NDC rectangle) may cover: a superset, clamped.
ivec4 pixelRect(vec2 lo, vec2 hi) {
    ivec2 last = ivec2(uViewport) - 1;
    ivec2 p0 = clamp(ivec2(floor((lo * 0.5 + 0.5) * uViewport)), ivec2(0), last);
    ivec2 p1 = clamp(ivec2(floor((hi * 0.5 + 0.5) * uViewport)), ivec2(0), last);
    return ivec4(p0, p1);
}

float hzbTexel(int level, ivec2 t) { return hzb[uHzbOffset[level] + t.y * uHzbSize[level].x + t.x]; }

// The functions below read a level's offset and row length once, not once a texel: llvmpipe
// indexes a uniform array with a varying index lane by lane (measured: a third of the hole
// fill's time went there).

// The farthest depth over the inclusive pixel rectangle r: at the level where it spans at
// most two texels per axis, the least of those (at most 2 x 2) texels. For glyphs.
float hzbFarthest(ivec4 r) {
    int extent = max(r.z - r.x, r.w - r.y) + 1;
    int level = 0;
    while ((1 << level) < extent && level < uHzbMaxLevel) ++level;
    ivec2 size = uHzbSize[level];
    int offset = uHzbOffset[level];
    ivec2 t0 = r.xy >> level;
    ivec2 t1 = min(r.zw >> level, size - 1);
    int row0 = offset + t0.y * size.x, row1 = offset + t1.y * size.x;
    return min(min(hzb[row0 + t0.x], hzb[row0 + t1.x]), min(hzb[row1 + t0.x], hzb[row1 + t1.x]));
}

// Whether a small ray-cast glyph (view-space centre c, radius r, footprint f, nearest depth
// `nearest`) is behind HZB level 0 at every pixel its sphere covers: the per-pixel test after the
// coarse one, which reads whole texels around the footprint and lets through a glyph hidden
// everywhere on its own pixels while a deeper gap shows beside it (a crystal of touching spheres
// has them all over). Conservative: a pixel counts when its ray meets the sphere grown by 1/1024
// of its radius, and the glyph pass discards the same fragments (glyph.frag's early test), so
// no pixel the glyph would draw is left out.
const int kExactTestPixels = 10;  // footprints up to 10 x 10 pixels: larger ones are few
bool hiddenAtItsPixels(vec3 c, float r, vec2 lo, vec2 hi, float nearest) {
    ivec4 rect = pixelRect(lo, hi);
    if (rect.z - rect.x >= kExactTestPixels || rect.w - rect.y >= kExactTestPixels) return false;
    int stride = uHzbSize[0].x;
    float grown = r * (1.0 + 1.0 / 1024.0);
    for (int y = rect.y; y <= rect.w; ++y)
        for (int x = rect.x; x <= rect.z; ++x) {
            if (!(nearest > hzb[y * stride + x])) continue;  // covered nearer here
            vec3 dir = pixelRay(vec2(x, y) + 0.5);
            float tNear, tFar;
            if (intersectSphere(c, grown, dir, tNear, tFar)) return false;
        }
    return true;
}

// The same, at the finest level where r spans at most `span` texels per axis, reading all of
// them: a tighter answer for the few, large cell boxes (2 x 2 texels of a coarse level can
// cover four times the box's footprint).
float hzbFarthestFine(ivec4 r, int span) {
    int extent = max(r.z - r.x, r.w - r.y) + 1;
    int level = 0;
    while ((1 << level) * (span - 1) < extent && level < uHzbMaxLevel) ++level;
    ivec2 size = uHzbSize[level];
    int offset = uHzbOffset[level];
    ivec2 t0 = r.xy >> level;
    ivec2 t1 = min(r.zw >> level, size - 1);
    float d = 1.0;
    for (int y = t0.y; y <= t1.y; ++y) {
        int row = offset + y * size.x;
        for (int x = t0.x; x <= t1.x; ++x) d = min(d, hzb[row + x]);
    }
    return d;
}
