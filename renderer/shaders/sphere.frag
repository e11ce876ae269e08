// Ray casts the sphere in its own frame (origin = eye - centre) with the cancellation-free
// quadratic of Haines et al., "Precision Improvements for Ray/Sphere Intersection" (Ray Tracing
// Gems, 2019), and writes its exact depth. The quad's depth is the sphere's nearest point, so
// the written depth is never nearer: layout(depth_less) keeps early depth tests valid.
#include "common.glsl"

flat in vec3 vCentre;
flat in float vRadius;
flat in vec3 vColour;
flat in int vSplat;

layout(depth_less) out float gl_FragDepth;
layout(location = 0) out vec4 outColour;

void main() {
    if (vSplat != 0) {
        outColour = vec4(shadeSplat(vColour), 1.0);
        gl_FragDepth = gl_FragCoord.z;
        return;
    }
    vec2 ndc = gl_FragCoord.xy / uViewport * 2.0 - 1.0;
    vec3 dir = normalize(vec3(ndc / uProjScale, -1.0));
    vec3 f = -vCentre;                   // ray origin relative to the centre
    float r = vRadius;
    float b = -dot(f, dir);
    vec3 l = f + b * dir;                // centre-to-ray offset, perpendicular to the ray
    float ll = length(l);
    float disc = (r - ll) * (r + ll);
    if (disc < 0.0) discard;
    float q = b + (b >= 0.0 ? 1.0 : -1.0) * sqrt(disc);
    float c = dot(f, f) - r * r;
    float t0 = q != 0.0 ? c / q : 0.0;
    float t1 = q;
    float tNear = min(t0, t1), tFar = max(t0, t1);
    float wPerT = -dir.z;
    float t = tNear;
    float facing = 1.0;
    if (tNear * wPerT < uNear) {         // near plane cuts the sphere, or the eye is inside it:
        t = tFar;                        // show the inside of the far half
        facing = -1.0;
        if (tFar * wPerT < uNear) discard;
    }
    vec3 normal = facing * (f + t * dir) / r;
    outColour = vec4(shade(vColour, dot(normal, -dir)), 1.0);
    gl_FragDepth = min(reversedDepth(t * wPerT), gl_FragCoord.z);
}
