// Screen-space ambient occlusion (docs/RENDERING.md "Ambient occlusion"): for each pixel of the
// G-buffer, the share of kDirections rays over its normal's hemisphere (cosine-weighted, as the
// CPU reference samples them) that meet a visible surface within uAoRadius, each ray marched in
// kSteps steps against the depth buffer: a step is blocked where the surface seen there lies
// in front of it, by no more than a slab of 2 uAoRadius (farther, the ray passes behind it).
// The directions turn with the pixel's place in a 4 x 4 tile, which the shading pass's 4 x 4
// mean averages: 128 directions in all. Writes 1 - the share blocked (1: open).
#include "common.glsl"

layout(binding = 0) uniform sampler2D uDepth;
layout(binding = 1) uniform sampler2D uNormals;
layout(binding = 2) uniform usampler2D uId;
uniform float uAoRadius;

layout(location = 0) out float outOpen;

const int kDirections = 8;
const int kSteps = 4;
const float kTau = 6.28318530718;

float radicalInverse(uint i) { return float(bitfieldReverse(i)) * 2.3283064365386963e-10; }

// The view-space point a pixel shows at a reversed depth.
vec3 viewPoint(vec2 fragCoord, float depth) {
    vec3 dir = pixelRay(fragCoord);
    return dir * ((uNear / depth) / -dir.z);
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    float depth = texelFetch(uDepth, p, 0).r;
    if (texelFetch(uId, p, 0).r == 0u || !(depth > 0.0)) {
        outOpen = 1.0;
        return;
    }
    vec3 P = viewPoint(gl_FragCoord.xy, depth);
    vec3 N = normalize(texelFetch(uNormals, p, 0).xyz * 2.0 - 1.0);
    // An orthonormal frame about N (Duff et al., "Building an orthonormal basis, revisited").
    float s = N.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + N.z);
    float b = N.x * N.y * a;
    vec3 T = vec3(1.0 + s * N.x * N.x * a, s * b, -s * N.x);
    vec3 B = vec3(b, s + N.y * N.y * a, -N.y);
    float turn = kTau * (float(((p.x & 3) << 2) | (p.y & 3)) + 0.5) / 16.0;
    float bias = 0.02 * uAoRadius + 1e-4 * -P.z;
    int blocked = 0;
    for (int i = 0; i < kDirections; ++i) {
        float u = (float(i) + 0.5) / float(kDirections);
        float phi = kTau * radicalInverse(uint(i)) + turn;
        float r = sqrt(u);
        vec3 d = T * (r * cos(phi)) + B * (r * sin(phi)) + N * sqrt(max(1.0 - u, 0.0));
        bool hit = false;
        for (int k = 1; k <= kSteps && !hit; ++k) {
            vec3 q = P + d * (uAoRadius * float(k) / float(kSteps));
            float w = -q.z;
            if (w <= uNear) break;
            vec2 ndc = q.xy / w * uProjScale;
            if (any(greaterThan(abs(ndc), vec2(1.0)))) break;
            ivec2 at = min(ivec2((ndc * 0.5 + 0.5) * uViewport), ivec2(uViewport) - 1);
            float seen = texelFetch(uDepth, at, 0).r;
            if (!(seen > 0.0)) continue;
            float behind = w - uNear / seen;
            hit = behind > bias && behind < 2.0 * uAoRadius;
        }
        blocked += hit ? 1 : 0;
    }
    outOpen = 1.0 - float(blocked) / float(kDirections);
}
