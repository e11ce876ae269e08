// Two HZB levels at once: L + 1 and L + 2 from level L (or, with uFromDepth, levels 0, 1 and 2
// from the pre-pass depth, padded with 0, nothing there, to a power of two). One invocation a
// 4 x 4 block of level L: each texel of L + 1 keeps the farthest (least) of its 2 x 2 below, and
// the texel of L + 2 the farthest of those. Half the passes and a sixteenth of the invocations
// of one pass a level, one a texel: on llvmpipe each workgroup costs microseconds before it works.
layout(local_size_x = 16, local_size_y = 16) in;
layout(binding = 0) uniform sampler2D uDepth;
layout(std430, binding = 9) buffer Hzb { float hzb[]; };
uniform bool uFromDepth;
uniform ivec2 uDepthSize;
uniform int uOffset[3];    // levels L, L + 1, L + 2 in hzb[]
uniform ivec2 uSize[3];
uniform bool uSecond;      // whether there is a level L + 2 to write
uniform bool uMerge;       // with uFromDepth: level 0 keeps what it holds where that is nearer (HoleFill's fills)

float below(ivec2 q) {
    q = min(q, uSize[0] - 1);
    if (uFromDepth) {
        float d = all(lessThan(q, uDepthSize)) ? texelFetch(uDepth, q, 0).r : 0.0;
        return uMerge ? max(d, hzb[q.y * uSize[0].x + q.x]) : d;
    }
    return hzb[uOffset[0] + q.y * uSize[0].x + q.x];
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, max((uSize[0] + 3) / 4, ivec2(1))))) return;
    float farthest = 1.0;
    for (int by = 0; by < 2; ++by)
        for (int bx = 0; bx < 2; ++bx) {
            ivec2 t = p * 2 + ivec2(bx, by);  // a texel of L + 1
            float d = 1.0;
            for (int dy = 0; dy < 2; ++dy)
                for (int dx = 0; dx < 2; ++dx) {
                    ivec2 q = t * 2 + ivec2(dx, dy);
                    float v = below(q);
                    if (uFromDepth && all(lessThan(q, uSize[0]))) hzb[q.y * uSize[0].x + q.x] = v;
                    d = min(d, v);
                }
            if (all(lessThan(t, uSize[1]))) {
                hzb[uOffset[1] + t.y * uSize[1].x + t.x] = d;
                farthest = min(farthest, d);
            }
        }
    if (uSecond && all(lessThan(p, uSize[2]))) hzb[uOffset[2] + p.y * uSize[2].x + p.x] = farthest;
}
