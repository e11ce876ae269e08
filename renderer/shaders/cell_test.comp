// Tests cell boxes (relative to the eye, in front of the near plane) against the HZB in one
// dispatch: a box is hidden when its nearest point is farther than the farthest occluder depth
// over the pixels its projection covers.
#include "common.glsl"
#include "hzb.glsl"

layout(local_size_x = 64) in;
layout(std430, binding = 1) readonly buffer Boxes { vec4 boxes[]; };  // lo, hi pairs (xyz)
layout(std430, binding = 2) writeonly buffer Visible { uint visible[]; };
uniform uint uCount;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= uCount) return;
    vec3 lo = boxes[2u * i].xyz, hi = boxes[2u * i + 1u].xyz;
    vec2 ndcLo = vec2(1e30), ndcHi = vec2(-1e30);
    float wMin = 1e30;
    for (int k = 0; k < 8; ++k) {
        vec3 corner = mix(lo, hi, vec3(k & 1, (k >> 1) & 1, (k >> 2) & 1));
        vec3 c = uViewRotation * corner;
        float w = -c.z;
        if (w <= uNear) {  // float disagrees with the CPU's double: keep the cell
            visible[i] = 1u;
            return;
        }
        wMin = min(wMin, w);
        vec2 ndc = c.xy / w * uProjScale;
        ndcLo = min(ndcLo, ndc);
        ndcHi = max(ndcHi, ndc);
    }
    if (any(greaterThan(ndcLo, vec2(1.0))) || any(lessThan(ndcHi, vec2(-1.0)))) {
        visible[i] = 0u;
        return;
    }
    visible[i] = reversedDepth(wMin) >= hzbFarthestFine(pixelRect(ndcLo, ndcHi), 8) ? 1u : 0u;
}
