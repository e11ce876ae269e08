// Shared by the glyph shaders. View space: the eye at the origin looking along -z; "w" is the
// distance along the view direction (w = -z). Depth is reversed and infinite: depth = near / w,
// 1 at the near plane, approaching 0 far away (float depth buffer, GL_GREATER). "Farther"
// therefore means a smaller depth value, and the HZB keeps the minimum of each 2 x 2 block.

uniform vec3 uEyeHigh;        // the eye, split into two floats so that eye == hi + lo exactly
uniform vec3 uEyeLow;         //   as a double; (p - hi) - lo keeps precision far from the origin
uniform mat3 uViewRotation;
uniform vec2 uProjScale;      // (1 / (aspect tan(fov/2)), 1 / tan(fov/2))
uniform vec2 uViewport;       // pixels
uniform float uNear;
uniform float uSplatThreshold;  // glyphs whose projection is narrower (pixels) become splats
// The clip (docs/RENDERING.md "Clip"): uClipCount half-spaces dot(n, x) <= d kept (xyz = n,
// w = d), in the scene's frame and in view space. Without uClipCap a sphere goes whole when its
// centre lies outside; with it a sphere is cut open where a plane crosses it, with a flat cap.
uniform int uClipCount;
uniform bool uClipCap;
uniform vec4 uClipScene[3];
uniform vec4 uClipView[3];

float reversedDepth(float w) { return uNear / w; }

vec3 toView(vec3 worldPosition) { return uViewRotation * ((worldPosition - uEyeHigh) - uEyeLow); }

vec3 shade(vec3 base, float nDotV) {
    float d = max(nDotV, 0.0);
    return base * (K_AMBIENT + K_DIFFUSE * d) + vec3(K_SPECULAR * pow(d, K_SHININESS));
}

// shade() with ambient occlusion: `open` (1: nothing near blocks the sky) darkens the ambient
// and diffuse terms, not the highlight.
vec3 shadeOpen(vec3 base, float nDotV, float open) {
    float d = max(nDotV, 0.0);
    return base * (K_AMBIENT + K_DIFFUSE * d) * open + vec3(K_SPECULAR * pow(d, K_SHININESS));
}

// The mean of shade() over a sphere's projected disc (for a distant sphere n.v = cos(theta), and
// the disc-area mean of cos^k is 2 / (k + 2)): the flat colour that best stands in for the
// ray-cast sphere when it covers a single pixel.
vec3 shadeSplat(vec3 base) {
    return base * (K_AMBIENT + K_DIFFUSE * (2.0 / 3.0)) + vec3(K_SPECULAR * 2.0 / (K_SHININESS + 2.0));
}
vec3 shadeSplatOpen(vec3 base, float open) {
    return base * (K_AMBIENT + K_DIFFUSE * (2.0 / 3.0)) * open + vec3(K_SPECULAR * 2.0 / (K_SHININESS + 2.0));
}

// Slopes (u / w) of the two tangents from the eye to a circle of radius r centred at (u, w),
// in one view-space axis plane. Needs u^2 + w^2 > r^2 and w > 0.
vec2 tangentSlopes(float u, float w, float r) {
    float t = sqrt(max(u * u + w * w - r * r, 0.0));
    float denLo = w * t + u * r;
    float denHi = w * t - u * r;
    float lo = denLo > 0.0 ? (u * t - w * r) / denLo : -1e30;
    float hi = denHi > 0.0 ? (u * t + w * r) / denHi : 1e30;
    return vec2(lo, hi);
}

const int kGlyphHidden = 0;     // behind the near plane, off screen or without radius
const int kGlyphRayCast = 1;
const int kGlyphSplat = 2;      // narrower than uSplatThreshold: one pixel, flat
const int kGlyphNearPlane = 3;  // crosses the near plane: full-screen quad, never culled

// Where a sphere (view-space centre c, radius r) lands on screen: the NDC rectangle of its
// exact projection (clamped to the screen), or for a splat a quarter-pixel quad around the
// centre of the pixel that holds its projected centre. Every glyph shader uses this one
// function, so the culling pass and the draw passes always agree.
struct Footprint {
    vec2 lo;
    vec2 hi;
    int kind;
};

Footprint glyphFootprint(vec3 c, float r) {
    Footprint f;
    f.lo = vec2(-1.0);
    f.hi = vec2(1.0);
    float w = -c.z;
    if (!(r > 0.0) || w + r <= uNear) {
        f.kind = kGlyphHidden;
        return f;
    }
    if (w - r <= uNear) {
        f.kind = kGlyphNearPlane;
        return f;
    }
    vec2 sx = tangentSlopes(c.x, w, r) * uProjScale.x;
    vec2 sy = tangentSlopes(c.y, w, r) * uProjScale.y;
    f.lo = vec2(sx.x, sy.x);
    f.hi = vec2(sx.y, sy.y);
    f.kind = kGlyphRayCast;
    vec2 extentPx = (f.hi - f.lo) * 0.5 * uViewport;
    if (max(extentPx.x, extentPx.y) < uSplatThreshold) {
        vec2 pixel = floor((c.xy / w * uProjScale * 0.5 + 0.5) * uViewport);
        f.lo = (pixel + 0.25) / uViewport * 2.0 - 1.0;
        f.hi = (pixel + 0.75) / uViewport * 2.0 - 1.0;
        f.kind = kGlyphSplat;
    }
    if (any(greaterThan(f.lo, vec2(1.0))) || any(lessThan(f.hi, vec2(-1.0)))) {
        f.kind = kGlyphHidden;
        return f;
    }
    f.lo = max(f.lo, vec2(-1.0));
    f.hi = min(f.hi, vec2(1.0));
    return f;
}

// The ray through this fragment's pixel centre (unit, view space).
vec3 pixelRay(vec2 fragCoord) {
    vec2 ndc = fragCoord / uViewport * 2.0 - 1.0;
    return normalize(vec3(ndc / uProjScale, -1.0));
}

// Ray/sphere in the sphere's own frame (origin = eye - centre) with the cancellation-free
// quadratic of Haines et al. (Ray Tracing Gems, 2019); renderer/reference/RaySphere.h is the
// same in C++. Returns false on a miss; tNear/tFar along the unit ray.
bool intersectSphere(vec3 centre, float r, vec3 dir, out float tNear, out float tFar) {
    vec3 f = -centre;
    float b = -dot(f, dir);
    vec3 l = f + b * dir;
    float ll = length(l);
    float disc = (r - ll) * (r + ll);
    if (disc < 0.0) return false;
    float q = b + (b >= 0.0 ? 1.0 : -1.0) * sqrt(disc);
    float c = dot(f, f) - r * r;
    float t0 = q != 0.0 ? c / q : 0.0;
    tNear = min(t0, q);
    tFar = max(t0, q);
    return true;
}

// Whether the clip removes a glyph (scene-frame centre p, radius r, glyphFootprint's kind) from
// every pass: its centre lies outside a plane, or, with caps, the whole sphere does (a splat
// goes by its centre either way). Every pass that draws, fills or culls asks this one function.
bool glyphClipped(vec3 p, float r, int kind) {
    for (int k = 0; k < uClipCount; ++k) {
        float reach = uClipCap && kind != kGlyphSplat ? r : 0.0;
        if (dot(uClipScene[k].xyz, p) > uClipScene[k].w + reach) return true;
    }
    return false;
}

// With caps: narrows [tIn, tOut] along the ray t * dir (unit, view space) to its part inside
// every plane; inPlane / outPlane name the plane that bounds it at each end (-1: the sphere).
// False when nothing is left. renderer/reference/CpuRaycaster.cpp does the same in double.
bool clipRay(vec3 dir, inout float tIn, inout float tOut, out int inPlane, out int outPlane) {
    inPlane = -1;
    outPlane = -1;
    for (int k = 0; k < uClipCount; ++k) {
        float den = dot(uClipView[k].xyz, dir);
        if (den == 0.0) {
            if (uClipView[k].w < 0.0) return false;  // parallel to the plane, outside it
            continue;
        }
        float t = uClipView[k].w / den;
        if (den < 0.0 && t > tIn) {
            tIn = t;
            inPlane = k;
        } else if (den > 0.0 && t < tOut) {
            tOut = t;
            outPlane = k;
        }
    }
    return tIn <= tOut;
}
