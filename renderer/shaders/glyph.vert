// One instance per glyph of a compact glyph list (written by cull.comp), four vertices (a
// triangle strip) per instance over glyphFootprint(). The glyph pass puts the quad at the
// sphere's nearest depth (the ray-cast depth is never nearer, so depth_less holds); the depth
// pre-pass (uPrepass) at its farthest, a conservative occluder. The pre-pass runs this same
// program, so its silhouettes are the glyph pass's to the last bit: a pixel a pre-pass glyph
// covers is a pixel that glyph covers in the frame.
#include "common.glsl"

uniform bool uPrepass;

layout(location = 0) in vec4 inPositionRadius;
layout(location = 1) in vec4 inColour;

flat out vec3 vCentre;
flat out float vRadius;
flat out vec3 vColour;
flat out int vSplat;
flat out uint vId;

void main() {
    vec3 c = toView(inPositionRadius.xyz);
    float r = inPositionRadius.w;
    Footprint f = glyphFootprint(c, r);
    vCentre = c;
    vRadius = r;
    vColour = inColour.rgb;
    vSplat = f.kind == kGlyphSplat ? 1 : 0;
    vId = uint(gl_InstanceID) + 1u;
    if (f.kind == kGlyphHidden) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        return;
    }
    float w = -c.z;
    float z = uPrepass ? reversedDepth(w + r) : (f.kind == kGlyphNearPlane ? 1.0 : reversedDepth(w - r));
    vec2 corner = vec2(gl_VertexID & 1, gl_VertexID >> 1);
    gl_Position = vec4(mix(f.lo, f.hi, corner), z, 1.0);
}
