// Ray casts the glyph and writes the G-buffer: its word (RGBA8 colour or column value, which
// the shading pass decodes), n.v along the pixel ray (all the
// headlight model needs; -1 marks a splat, shaded with the disc mean), the particle index + 1
// (0 = background) and the exact depth. The pre-pass (last frame's owners) writes the same
// targets: an occluder at its exact depth is conservative (the frame's depth at a pixel is
// never farther than that of any sphere covering it) and is part of the final image.
#include "common.glsl"
#include "hzb.glsl"

uniform bool uEarlyTest;  // HZB level 0 holds the pre-pass depth (see below)

flat in vec3 vCentre;
flat in float vRadius;
flat in uint vWord;
flat in int vSplat;
flat in uint vId;

layout(depth_less) out float gl_FragDepth;
layout(location = 0) out uint outWord;
layout(location = 1) out float outNDotV;
layout(location = 2) out uint outId;
layout(location = 3) out vec4 outNormal;  // view space, as n * 0.5 + 0.5 (the ambient occlusion's; written when bound)

void main() {
    // The quad lies at the sphere's nearest depth and the ray-cast depth is never nearer, so a
    // fragment whose quad is already behind the pre-pass depth fails GL_GEQUAL anyway: dropping
    // it before the ray cast changes nothing but the cost (llvmpipe cannot test early itself,
    // the shader writes gl_FragDepth).
    if (uEarlyTest && gl_FragCoord.z < hzbTexel(0, ivec2(gl_FragCoord.xy))) discard;
    outWord = vWord;
    outId = vId;
    if (vSplat != 0) {  // one pixel, at the sphere's nearest depth
        outNDotV = -1.0;
        outNormal = vec4(-pixelRay(gl_FragCoord.xy) * 0.5 + 0.5, 1.0);  // a splat faces the eye
        gl_FragDepth = gl_FragCoord.z;
        return;
    }
    vec3 dir = pixelRay(gl_FragCoord.xy);
    float tNear, tFar;
    if (!intersectSphere(vCentre, vRadius, dir, tNear, tFar)) discard;
    // Cut open by the clip: the ray's part inside the sphere and every plane, a plane's cap
    // where a plane bounds it.
    int inPlane = -1, outPlane = -1;
    if (uClipCap && !clipRay(dir, tNear, tFar, inPlane, outPlane)) discard;
    float wPerT = -dir.z;
    float t = tNear;
    float facing = 1.0;
    int plane = inPlane;
    if (tNear * wPerT < uNear) {         // near plane cuts the sphere, or the eye is inside it:
        t = tFar;                        // show the inside of the far half
        facing = -1.0;
        plane = outPlane;
        if (tFar * wPerT < uNear) discard;
    }
    gl_FragDepth = min(reversedDepth(t * wPerT), gl_FragCoord.z);
    vec3 normal = facing * (plane >= 0 ? uClipView[plane].xyz : (t * dir - vCentre) / vRadius);
    outNDotV = clamp(dot(normal, -dir), 0.0, 1.0);
    outNormal = vec4(normal * 0.5 + 0.5, 1.0);
}
