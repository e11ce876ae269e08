// Splats without the rasteriser (GlyphDraw, SplatPath::Compute): on llvmpipe a one-pixel quad
// costs about 0.75 us to set up and rasterise, a splat here about a third of that. Each splat of
// the list writes, into buffers by pixel, in two passes (a barrier between):
//   pass 0: the nearest splat depth at its pixel, among splats that pass the depth test against
//           the G-buffer after the rasterised glyphs (uGreater: GL_GREATER, else GL_GEQUAL);
//   pass 1: at that depth, the splat the rasteriser would have kept: the last drawn of equal
//           depths with GL_GEQUAL (atomicMax of index + 1), the first with GL_GREATER
//           (atomicMax of ~index).
// splat_resolve.frag then writes the winners into the G-buffer. Pixel and depth are exactly the
// ones glyph.vert gives a splat's quad, so the image equals the rasterised one.
#include "common.glsl"

layout(local_size_x = 64) in;
layout(binding = 0) uniform sampler2D uDepth;
layout(std430, binding = 1) readonly buffer Glyphs { uint glyphs[]; };
layout(std430, binding = 2) buffer SplatDepth { uint splatDepth[]; };    // reversed depth bits, 0: none
layout(std430, binding = 3) buffer SplatWinner { uint splatWinner[]; };  // see above, 0: none
// Pass 0 counts the list's splats and bounds their pixels (the resolve draws that rectangle only).
layout(std430, binding = 4) buffer Found { uint splatsFound; uint xMin; uint yMin; uint xMax; uint yMax; };
uniform uint uCount;
uniform int uPass;
uniform bool uGreater;

void main() {
    uint stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    uint mine = 0u;
    uvec2 lo = uvec2(0xffffffffu), hi = uvec2(0u);
    for (uint i = gl_GlobalInvocationID.x; i < uCount; i += stride) {
        vec4 pr = uintBitsToFloat(uvec4(glyphs[6u * i], glyphs[6u * i + 1u], glyphs[6u * i + 2u], glyphs[6u * i + 3u]));
        vec3 c = toView(pr.xyz);
        Footprint f = glyphFootprint(c, pr.w);
        if (f.kind != kGlyphSplat || glyphClipped(pr.xyz, pr.w, f.kind)) continue;
        // The quad spans the pixel's [0.25, 0.75]: its only covered centre is that pixel's.
        ivec2 p = ivec2(floor((f.lo * 0.5 + 0.5) * uViewport));
        uint pixel = uint(p.y) * uint(uViewport.x) + uint(p.x);
        float depth = reversedDepth(-c.z - pr.w);
        uint bits = floatBitsToUint(depth);  // positive floats order as their bits
        if (uPass == 0) {
            float below = texelFetch(uDepth, p, 0).r;
            // Read first: most splats are not the nearest at their pixel, and llvmpipe runs
            // atomics lane by lane (a stale read only costs the atomic).
            if ((uGreater ? depth > below : depth >= below) && bits > splatDepth[pixel]) atomicMax(splatDepth[pixel], bits);
            ++mine;
            lo = min(lo, uvec2(p));
            hi = max(hi, uvec2(p));
        } else if (splatDepth[pixel] == bits) {
            uint key = uGreater ? ~i : i + 1u;
            if (key > splatWinner[pixel]) atomicMax(splatWinner[pixel], key);
        }
    }
    if (mine > 0u) {
        atomicAdd(splatsFound, mine);
        atomicMin(xMin, lo.x);
        atomicMin(yMin, lo.y);
        atomicMax(xMax, hi.x);
        atomicMax(yMax, hi.y);
    }
}
