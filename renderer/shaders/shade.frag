// Deferred shading: one pass over the G-buffer.
#include "common.glsl"

layout(binding = 0) uniform sampler2D uAlbedo;
layout(binding = 1) uniform sampler2D uNDotV;
layout(binding = 2) uniform usampler2D uId;
uniform vec3 uBackground;

layout(location = 0) out vec4 outColour;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    if (texelFetch(uId, p, 0).r == 0u) {
        outColour = vec4(uBackground, 1.0);
        return;
    }
    vec3 albedo = texelFetch(uAlbedo, p, 0).rgb;
    float nv = texelFetch(uNDotV, p, 0).r;
    outColour = vec4(nv < -0.5 ? shadeSplat(albedo) : shade(albedo, nv), 1.0);
}
