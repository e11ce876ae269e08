// Ray casts the glyph and writes the G-buffer: albedo, n.v along the pixel ray (all the
// headlight model needs; -1 marks a splat, shaded with the disc mean), the glyph's id in the
// compact list (+1; 0 = background) and the exact depth. The depth pre-pass (uPrepass, a
// depth-only framebuffer) runs the same code and keeps only the depth: an occluder at its exact
// depth is conservative (the frame's depth at a pixel is never farther than that of any sphere
// covering it) and, being the glyph pass's own depth to the bit, never fails GL_GEQUAL there.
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
    if (vSplat != 0) {  // one pixel, at the sphere's nearest depth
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
    gl_FragDepth = min(reversedDepth(t * wPerT), gl_FragCoord.z);
    if (uPrepass) return;
    vec3 normal = facing * (t * dir - vCentre) / vRadius;
    outNDotV = clamp(dot(normal, -dir), 0.0, 1.0);
}
