// Ray casts the glyph and writes the G-buffer: albedo, n.v along the pixel ray (all the
// headlight model needs; -1 marks a splat, shaded with the disc mean), the glyph's id in the
// compact list (+1; 0 = background) and the exact depth. In the pre-pass (uPrepass, a
// depth-only framebuffer) the same coverage test runs and the flat far depth is written.
#include "common.glsl"

uniform bool uPrepass;

flat in vec3 vCentre;
flat in float vRadius;
flat in vec3 vColour;
flat in int vSplat;
flat in uint vId;

layout(depth_less) out float gl_FragDepth;
layout(location = 0) out vec4 outAlbedo;
layout(location = 1) out float outNDotV;
layout(location = 2) out uint outId;

void main() {
    outAlbedo = vec4(vColour, 1.0);
    outId = vId;
    if (vSplat != 0) {  // one pixel; in the pre-pass gl_FragCoord.z is the far depth
        outNDotV = -1.0;
        gl_FragDepth = gl_FragCoord.z;
        return;
    }
    vec3 dir = pixelRay(gl_FragCoord.xy);
    float tNear, tFar;
    if (!intersectSphere(vCentre, vRadius, dir, tNear, tFar)) discard;
    float wPerT = -dir.z;
    float t = tNear;
    float facing = 1.0;
    if (tNear * wPerT < uNear) {         // near plane cuts the sphere, or the eye is inside it:
        t = tFar;                        // show the inside of the far half
        facing = -1.0;
        if (tFar * wPerT < uNear) discard;
    }
    if (uPrepass) {
        gl_FragDepth = gl_FragCoord.z;
        return;
    }
    vec3 normal = facing * (t * dir - vCentre) / vRadius;
    outNDotV = clamp(dot(normal, -dir), 0.0, 1.0);
    gl_FragDepth = min(reversedDepth(t * wPerT), gl_FragCoord.z);
}
