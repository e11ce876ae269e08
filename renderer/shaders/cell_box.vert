// A cell box (relative to the eye) as 12 triangles, for a hardware occlusion query.
#include "common.glsl"

uniform vec3 uBoxLo;
uniform vec3 uBoxHi;

const int kCorners[36] = int[](0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                               2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5);

void main() {
    int k = kCorners[gl_VertexID];
    vec3 corner = mix(uBoxLo, uBoxHi, vec3(k & 1, (k >> 1) & 1, (k >> 2) & 1));
    vec3 c = uViewRotation * corner;
    // Reversed infinite projection: z_ndc = near / w.
    gl_Position = vec4(c.xy * uProjScale, uNear, -c.z);
}
