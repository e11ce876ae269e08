// One instance per glyph of a compact glyph list (written by cull.comp), four vertices (a
// triangle strip) per instance over glyphFootprint(), at the sphere's nearest depth (the
// ray-cast depth is never nearer, so depth_less holds). Last frame's owners (the pre-pass) and
// the frame's other glyphs go through this one program, so their pixels and depths agree to
// the bit.
#include "common.glsl"

layout(location = 0) in vec4 inPositionRadius;
layout(location = 1) in uint inWord;  // RGBA8 colour, or a column value's bits
layout(location = 2) in uint inParticle;
uniform bool uSkipSplats;  // splats are computed (splats.comp) or drawn as points, not as quads
uniform bool uPoints;      // drawing GL_POINTS: splats only, one pixel at the quad's pixel centre

flat out vec3 vCentre;
flat out float vRadius;
flat out uint vWord;
flat out int vSplat;
flat out uint vId;

void main() {
    vec3 c = toView(inPositionRadius.xyz);
    float r = inPositionRadius.w;
    Footprint f = glyphFootprint(c, r);
    vCentre = c;
    vRadius = r;
    vWord = inWord;
    vSplat = f.kind == kGlyphSplat ? 1 : 0;
    vId = inParticle + 1u;
    if (f.kind == kGlyphHidden || glyphClipped(inPositionRadius.xyz, r, f.kind) || (uSkipSplats && f.kind == kGlyphSplat) || (uPoints && f.kind != kGlyphSplat)) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        return;
    }
    float w = -c.z;
    float z = f.kind == kGlyphNearPlane ? 1.0 : reversedDepth(w - r);
    vec2 corner = uPoints ? vec2(0.5) : vec2(gl_VertexID & 1, gl_VertexID >> 1);
    gl_Position = vec4(mix(f.lo, f.hi, corner), z, 1.0);
    gl_PointSize = 1.0;
}
