// Marks the glyphs of a compact list that own at least one pixel of the finished frame.
layout(local_size_x = 16, local_size_y = 16) in;
layout(binding = 0) uniform usampler2D uIds;
layout(std430, binding = 1) buffer Owners { uint owners[]; };

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, textureSize(uIds, 0)))) return;
    uint id = texelFetch(uIds, p, 0).r;
    if (id != 0u) owners[id - 1u] = 1u;  // racing writes store the same value
}
