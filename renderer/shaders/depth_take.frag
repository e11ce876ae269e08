// Drawn full screen over the G-buffer with the depth test GL_GREATER (reversed: nearer passes):
// where the tiles other ranks shared lie nearer than the pixel's depth, the pixel takes their
// depth with no glyph (word, n.v and id 0), so what lies behind is culled and the pre-pass glyph
// there owns the pixel no more (renderer/dist/OccluderShare).
layout(binding = 0) uniform sampler2D uShared;  // a texel a tile
uniform int uTile;

out float gl_FragDepth;
layout(location = 0) out uint outWord;
layout(location = 1) out float outNDotV;
layout(location = 2) out uint outId;

void main() {
    float d = texelFetch(uShared, ivec2(gl_FragCoord.xy) / uTile, 0).r;
    if (d <= 0.0) discard;
    gl_FragDepth = d;
    outWord = 0u;
    outNDotV = 0.0;
    outId = 0u;
}
