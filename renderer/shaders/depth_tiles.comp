// Each tile of uTile x uTile pixels: the farthest depth of its pixels (reversed depth: the
// smallest; a pixel without a glyph counts as 0, infinitely far). What ranks share of their
// pre-pass so that each culls what the others hide (renderer/dist/OccluderShare).
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0) uniform sampler2D uDepth;
layout(binding = 1) uniform usampler2D uIds;
layout(std430, binding = 1) writeonly buffer Tiles { float tiles[]; };
uniform int uTile;
uniform ivec2 uTiles;  // tiles across and down

void main() {
    ivec2 t = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(t, uTiles))) return;
    ivec2 size = textureSize(uDepth, 0);
    ivec2 lo = t * uTile, hi = min(lo + uTile, size);
    float farthest = 1.0;
    for (int y = lo.y; y < hi.y; ++y)
        for (int x = lo.x; x < hi.x; ++x) {
            ivec2 p = ivec2(x, y);
            farthest = min(farthest, texelFetch(uIds, p, 0).r != 0u ? texelFetch(uDepth, p, 0).r : 0.0);
        }
    tiles[t.y * uTiles.x + t.x] = farthest;
}
