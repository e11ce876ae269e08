// Deferred shading: one pass over the G-buffer.
#include "common.glsl"
#include "colour_maps.glsl"

layout(binding = 0) uniform usampler2D uWord;  // the glyph's RGBA8 colour, or its column value's bits
layout(binding = 1) uniform sampler2D uNDotV;
layout(binding = 2) uniform usampler2D uId;
uniform vec3 uBackground;
// Picked particles' glyph ids (index + 1; 0: none): tinted, and ringed by an outline two pixels
// wide so that a sphere of a pixel or two still shows. Never set for stills or references.
uniform uvec2 uHighlight;
// uColumn: the words are column values, shown through colourMap(uMap, value, uRange).
uniform bool uColumn;
uniform int uMap;
uniform vec2 uRange;
// Ambient occlusion (ao.frag's, per pixel): the mean over the 4 x 4 tile around the pixel of the
// pixels at about its depth, which averages the tile's 16 turns of the directions.
uniform bool uAo;
uniform float uAoRadius;
layout(binding = 3) uniform sampler2D uOpen;
layout(binding = 4) uniform sampler2D uDepth;
// Set to 1 where a splat shows (every writer writes the same value: no atomic needed), so the
// frame can say it is not the reference's picture (DeferredShading::splatsShown).
layout(std430, binding = 5) buffer SplatShown { uint splatShown; };

layout(location = 0) out vec4 outColour;

const vec3 kHighlight = vec3(1.0, 0.78, 0.1);

bool highlighted(uint id) { return id != 0u && (id == uHighlight.x || id == uHighlight.y); }

// Whether a pixel within two of p (not p) shows a highlighted glyph.
bool nearHighlight(ivec2 p) {
    ivec2 size = textureSize(uId, 0);
    for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
            ivec2 q = p + ivec2(dx, dy);
            if ((dx != 0 || dy != 0) && all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size)) && highlighted(texelFetch(uId, q, 0).r)) return true;
        }
    return false;
}

float openness(ivec2 p) {
    ivec2 size = textureSize(uOpen, 0);
    float w = uNear / texelFetch(uDepth, p, 0).r;
    float sum = 0.0, n = 0.0;
    for (int dy = -1; dy <= 2; ++dy)
        for (int dx = -1; dx <= 2; ++dx) {
            ivec2 q = clamp(p + ivec2(dx, dy), ivec2(0), size - 1);
            float dq = texelFetch(uDepth, q, 0).r;
            if (!(dq > 0.0) || abs(uNear / dq - w) > 0.5 * uAoRadius) continue;
            sum += texelFetch(uOpen, q, 0).r;
            n += 1.0;
        }
    return n > 0.0 ? sum / n : 1.0;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    uint id = texelFetch(uId, p, 0).r;
    float nv = texelFetch(uNDotV, p, 0).r;
    if (id != 0u && nv < -0.5) splatShown = 1u;
    bool anyHighlight = uHighlight != uvec2(0u);
    if (anyHighlight && !highlighted(id) && nearHighlight(p)) {
        outColour = vec4(kHighlight, 1.0);
        return;
    }
    if (id == 0u) {
        outColour = vec4(uBackground, 1.0);
        return;
    }
    uint word = texelFetch(uWord, p, 0).r;
    vec3 albedo = uColumn ? colourMap(uMap, uintBitsToFloat(word), uRange) : unpackUnorm4x8(word).rgb;
    if (anyHighlight && highlighted(id)) albedo = mix(albedo, kHighlight, 0.6);
    if (uAo) {
        float open = openness(p);
        outColour = vec4(nv < -0.5 ? shadeSplatOpen(albedo, open) : shadeOpen(albedo, nv, open), 1.0);
        return;
    }
    outColour = vec4(nv < -0.5 ? shadeSplat(albedo) : shade(albedo, nv), 1.0);
}
