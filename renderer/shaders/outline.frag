// An edge of the simulation cell, where no sphere in the G-buffer lies in front of it.
#include "common.glsl"

layout(binding = 4) uniform sampler2D uDepth;
uniform vec3 uColour;
in float vW;
layout(location = 0) out vec4 outColour;

void main() {
    float depth = reversedDepth(vW);
    float glyphs = texelFetch(uDepth, ivec2(gl_FragCoord.xy), 0).r;
    if (glyphs > depth * (1.0 + 1e-5)) discard;  // a sphere is nearer (reversed depth: larger is nearer)
    outColour = vec4(uColour, 1.0);
}
