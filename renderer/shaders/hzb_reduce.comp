// One HZB level from the one below: the farthest (least) of each 2 x 2 block.
layout(local_size_x = 16, local_size_y = 16) in;
layout(std430, binding = 9) buffer Hzb { float hzb[]; };
uniform int uFinerOffset;
uniform ivec2 uFinerSize;
uniform int uCoarserOffset;
uniform ivec2 uCoarserSize;

float finer(ivec2 q) {
    q = min(q, uFinerSize - 1);
    return hzb[uFinerOffset + q.y * uFinerSize.x + q.x];
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, uCoarserSize))) return;
    ivec2 q = p * 2;
    float d = min(min(finer(q), finer(q + ivec2(1, 0))), min(finer(q + ivec2(0, 1)), finer(q + ivec2(1, 1))));
    hzb[uCoarserOffset + p.y * uCoarserSize.x + p.x] = d;
}
