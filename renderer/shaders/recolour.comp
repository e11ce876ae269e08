// Gives the glyphs of a list the words of another colouring (GlyphCulling::recolour): for each
// of the first uCount glyphs whose particle lies in the bound chunk [uChunkBase, uChunkBase +
// uChunkCount), its RGBA8 colour (own or its type's) or the bits of its value in the bound
// column, as cull.comp writes them. Last frame's owners keep their places and depths when the
// colouring changes, and the culling keeps them.
layout(local_size_x = 128) in;

layout(std140, binding = 0) uniform TypeTable { vec4 typeColourRadius[256]; };
layout(std430, binding = 1) buffer Glyphs { uint glyphs[]; };  // 6 words a glyph: x, y, z, radius, word, particle index
layout(std430, binding = 2) readonly buffer TypeIds { uint typeWords[]; };
layout(std430, binding = 4) readonly buffer Colours { uint colours[]; };
layout(std430, binding = 5) readonly buffer Scalars { float scalars[]; };

uniform uint uCount, uFirst, uChunkBase, uChunkCount;
uniform bool uHasTypes, uHasColours, uColourByScalar;

void main() {
    uint g = uFirst + gl_GlobalInvocationID.x;
    if (g >= uCount) return;
    uint pid = glyphs[6u * g + 5u];
    if (pid < uChunkBase || pid - uChunkBase >= uChunkCount) return;
    uint i = pid - uChunkBase;
    uint word;
    if (uColourByScalar) {
        word = floatBitsToUint(scalars[i]);
    } else if (uHasColours) {
        word = colours[i];
    } else {
        uint type = uHasTypes ? (typeWords[i >> 2u] >> ((i & 3u) * 8u)) & 0xffu : 0u;
        word = packUnorm4x8(vec4(typeColourRadius[type].rgb, 1.0));
    }
    glyphs[6u * g + 4u] = word;
}
