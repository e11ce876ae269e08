// One instance per glyph, four vertices (a triangle strip) per instance: the quad that bounds
// the sphere's projection exactly (tangent lines, not the centre +- radius), or a quarter-pixel
// quad around one pixel centre for a splat.
#include "common.glsl"

layout(location = 0) in vec3 inPosition;
layout(location = 1) in uint inType;
layout(location = 2) in float inRadius;   // < 0 (array disabled): use the type's radius
layout(location = 3) in vec4 inColour;    // r < 0 (array disabled): use the type's colour
layout(location = 4) in float inScalar;

uniform float uSplatThreshold;  // pixels
uniform bool uColourByScalar;
uniform vec2 uScalarRange;

flat out vec3 vCentre;
flat out float vRadius;
flat out vec3 vColour;
flat out int vSplat;

// Slopes (u / w) of the two tangents from the eye to a circle of radius r centred at (u, w),
// in one view-space axis plane. Needs u^2 + w^2 > r^2 and w > 0.
vec2 tangentSlopes(float u, float w, float r) {
    float t = sqrt(max(u * u + w * w - r * r, 0.0));
    float denLo = w * t + u * r;
    float denHi = w * t - u * r;
    float lo = denLo > 0.0 ? (u * t - w * r) / denLo : -1e30;
    float hi = denHi > 0.0 ? (u * t + w * r) / denHi : 1e30;
    return vec2(lo, hi);
}

void main() {
    vec3 rel = (inPosition - uEyeHigh) - uEyeLow;
    vec3 c = uViewRotation * rel;
    vec4 typeData = typeColourRadius[inType];
    float r = inRadius >= 0.0 ? inRadius : typeData.w;
    vec3 base = inColour.r >= 0.0 ? inColour.rgb : typeData.rgb;
    if (uColourByScalar) {
        float range = uScalarRange.y - uScalarRange.x;
        float t = range > 0.0 ? clamp((inScalar - uScalarRange.x) / range, 0.0, 1.0) : 0.5;
        base = isnan(inScalar) ? vec3(0.5) : viridis(t);
    }
    vCentre = c;
    vRadius = r;
    vColour = base;
    vSplat = 0;

    float w = -c.z;
    vec2 corner = vec2(gl_VertexID & 1, gl_VertexID >> 1);
    if (!(r > 0.0) || w + r <= uNear) {  // behind the near plane (or no radius): no fragments
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        return;
    }
    vec2 lo = vec2(-1.0), hi = vec2(1.0);
    float z = 1.0;  // depth of the quad: the sphere's nearest point, or the near plane
    if (w - r > uNear) {
        vec2 sx = tangentSlopes(c.x, w, r) * uProjScale.x;
        vec2 sy = tangentSlopes(c.y, w, r) * uProjScale.y;
        lo = vec2(sx.x, sy.x);
        hi = vec2(sx.y, sy.y);
        z = reversedDepth(w - r);
        vec2 extentPx = (hi - lo) * 0.5 * uViewport;
        if (max(extentPx.x, extentPx.y) < uSplatThreshold) {
            vec2 pixel = floor((vec2(c.x, c.y) / w * uProjScale * 0.5 + 0.5) * uViewport);
            lo = (pixel + 0.25) / uViewport * 2.0 - 1.0;
            hi = (pixel + 0.75) / uViewport * 2.0 - 1.0;
            vSplat = 1;
        }
        if (any(greaterThan(lo, vec2(1.0))) || any(lessThan(hi, vec2(-1.0)))) {  // off screen
            gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
            return;
        }
        lo = max(lo, vec2(-1.0));
        hi = min(hi, vec2(1.0));
    }
    gl_Position = vec4(mix(lo, hi, corner), z, 1.0);
}
