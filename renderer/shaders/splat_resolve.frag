// Writes the splats splats.comp chose into the G-buffer (drawn full screen, depth test off):
// the same word, n.v = -1 (a splat), id and depth as glyph.frag writes for a rasterised one.
// Clears its pixel's entries, so the buffers are zero again for the next use.
layout(std430, binding = 1) readonly buffer Glyphs { uint glyphs[]; };
layout(std430, binding = 2) buffer SplatDepth { uint splatDepth[]; };
layout(std430, binding = 3) buffer SplatWinner { uint splatWinner[]; };
uniform bool uGreater;
uniform int uWidth;

layout(location = 0) out uint outWord;
layout(location = 1) out float outNDotV;
layout(location = 2) out uint outId;
layout(location = 3) out vec4 outNormal;

void main() {
    uint pixel = uint(gl_FragCoord.y) * uint(uWidth) + uint(gl_FragCoord.x);
    uint key = splatWinner[pixel];
    if (key == 0u) discard;
    uint i = uGreater ? ~key : key - 1u;
    gl_FragDepth = uintBitsToFloat(splatDepth[pixel]);
    splatWinner[pixel] = 0u;
    splatDepth[pixel] = 0u;
    outWord = glyphs[6u * i + 4u];
    outNDotV = -1.0;
    outNormal = vec4(0.5, 0.5, 1.0, 1.0);  // facing the eye (+z in view space), near enough for a pixel
    outId = glyphs[6u * i + 5u] + 1u;
}
