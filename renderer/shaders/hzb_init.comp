// HZB level 0 from the pre-pass depth, padded with 0 (nothing there) to a power of two.
layout(local_size_x = 16, local_size_y = 16) in;
layout(binding = 0) uniform sampler2D uDepth;
layout(std430, binding = 9) writeonly buffer Hzb { float hzb[]; };
uniform ivec2 uDepthSize;
uniform ivec2 uLevelSize;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, uLevelSize))) return;
    hzb[p.y * uLevelSize.x + p.x] = all(lessThan(p, uDepthSize)) ? texelFetch(uDepth, p, 0).r : 0.0;
}
