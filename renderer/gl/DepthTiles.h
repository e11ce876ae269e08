#pragma once

#include "renderer/gl/GBuffer.h"
#include "renderer/gl/GlObjects.h"

#include <vector>

namespace glyphcast::gl {

// The GPU half of ranks that cull for each other (renderer/dist/OccluderShare): a G-buffer's
// depth reduced to tiles, each the farthest depth of its pixels (depth_tiles.comp), and tiles
// another process shared written back where they are nearer, with no glyph (depth_take.frag,
// through the depth test). Only the tiles cross to the host: tile x tile fewer values than
// pixels. Render thread only.
class DepthTiles {
public:
    DepthTiles();  // throws GlError

    // `tile` x `tile` pixels a value, rows bottom-up as GL holds them; (tiles across, down).
    std::vector<float> reduce(const GBuffer& target, int tile);
    // Where `tiles` (as reduce gives them) are nearer than a pixel's depth, the pixel takes the
    // tile's depth and its word, n.v and id become 0. Leaves the G-buffer bound for glyphs.
    void take(GBuffer& target, const std::vector<float>& tiles, int tile);

    static int across(int pixels, int tile) { return (pixels + tile - 1) / tile; }

private:
    gl::Program reduce_, take_;
    GLint reduceTile_, reduceTiles_, takeTile_;
    gl::Buffer buffer_;
    std::size_t capacity_ = 0;
    gl::Texture2D shared_;
    int sharedWidth_ = 0, sharedHeight_ = 0;
    gl::VertexArray vao_;
};

} // namespace glyphcast::gl
