#pragma once

// The one shading model of glyphcast, shared by the GL shaders (injected as #defines) and the
// CPU reference: Blinn-Phong with a white headlight at the eye, so L = V = H and the terms
// depend only on n.v. Colours are used as stored (no gamma step), so images compare directly.

#include <string>

namespace glyphcast::view::shading {

inline constexpr float kAmbient = 0.25f;
inline constexpr float kDiffuse = 0.75f;
inline constexpr float kSpecular = 0.30f;
inline constexpr float kShininess = 40.0f;

// Glyphs whose projected diameter is below this many pixels are drawn as one flat splat: the
// pixel holding the projected centre, at the sphere's nearest depth, with the mean shading of
// the sphere's disc (splatShade). Half a pixel: on every data set and view of docs/ACCURACY.md
// it leaves the picture the reference's, where 1 px changed a far view's sub-pixel glyphs by
// 35-41 dB and bought no measurable time on llvmpipe.
inline constexpr float kDefaultSplatThresholdPx = 0.5f;

// shade() of the shaders: colour of a surface point with normal.view = nDotV, per channel.
inline float shade(float base, float nDotV) {
    const float d = nDotV > 0.0f ? nDotV : 0.0f;
    float spec = 1.0f;
    for (int i = 0; i < static_cast<int>(kShininess); ++i) spec *= d;  // kShininess is integral
    return base * (kAmbient + kDiffuse * d) + kSpecular * spec;
}

// shadeSplat() of the shaders: the disc-area mean of shade() over a distant sphere.
inline float shadeSplat(float base) {
    return base * (kAmbient + kDiffuse * (2.0f / 3.0f)) + kSpecular * 2.0f / (kShininess + 2.0f);
}

// The same with ambient occlusion (shadeOpen, shadeSplatOpen): `open` in [0, 1], the share of
// the hemisphere nothing near blocks, darkens the ambient and diffuse terms, not the highlight.
inline float shadeOpen(float base, float nDotV, float open) {
    const float d = nDotV > 0.0f ? nDotV : 0.0f;
    float spec = 1.0f;
    for (int i = 0; i < static_cast<int>(kShininess); ++i) spec *= d;
    return base * (kAmbient + kDiffuse * d) * open + kSpecular * spec;
}
inline float shadeSplatOpen(float base, float open) {
    return base * (kAmbient + kDiffuse * (2.0f / 3.0f)) * open + kSpecular * 2.0f / (kShininess + 2.0f);
}

// The ambient occlusion's reach, in typical radii of the data (ParticleSet::typicalRadius)
// unless a frame names one.
inline constexpr float kAoReachRadii = 2.0f;

inline std::string glslDefines() {
    return "#define K_AMBIENT " + std::to_string(kAmbient) + "\n#define K_DIFFUSE " + std::to_string(kDiffuse) +
           "\n#define K_SPECULAR " + std::to_string(kSpecular) + "\n#define K_SHININESS " + std::to_string(kShininess) + "\n";
}

} // namespace glyphcast::view::shading