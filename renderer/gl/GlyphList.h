#pragma once

#include "renderer/gl/GlObjects.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace glyphcast::gl {

// A compact list of resolved glyphs on the GPU: 6 words each (x, y, z, radius, RGBA8, particle
// index), drawn as instances by glDrawArraysIndirect from `command` (whose instanceCount the
// culling shader increments) followed by six stats words (ray cast, splatted, culled by HZB,
// culled by view, skipped as already drawn, and of those culled by HZB the ones culled with
// their whole block). Render thread only.
struct GlyphCommand {
    std::uint32_t vertexCount, instanceCount, firstVertex, baseInstance;
    std::uint32_t rayCast, splatted, culledHzb, culledView, skippedOwners, culledBlocks, culledClip;
};

class GlyphList {
public:
    static constexpr std::size_t kGlyphWords = 6;
    static constexpr std::size_t kGlyphBytes = kGlyphWords * 4;

    GlyphList();

    // Grows (discarding the contents) so `glyphs` fit.
    void reserve(std::size_t glyphs);
    // Empties the list (count and stats to 0). A GPU-side write, ordered with other GL commands.
    void reset();
    // Reads the command back (waits for the GPU).
    GlyphCommand readCommand() const;
    // The particle indices of the first `count` glyphs (reads back: waits for the GPU).
    std::vector<std::uint32_t> readIndices(std::size_t count) const;

    std::size_t capacity() const { return capacity_; }
    std::size_t gpuBytes() const { return capacity_ * kGlyphBytes; }
    GLuint glyphs() const { return glyphs_.id(); }
    GLuint command() const { return command_.id(); }

private:
    std::size_t capacity_ = 0;
    gl::Buffer glyphs_, command_;
};

} // namespace glyphcast::gl