#pragma once

#include <cstdint>
#include <vector>

namespace glyphcast::view {

// The G-buffer's layers on the host, rows bottom-up as GL holds them: what the CPU renderer
// writes (renderer/cpu) and a distributed frame composites across ranks (renderer/dist) before
// the GL shading pass shades them (gl::GBuffer::writeLayers). words: a glyph's RGBA8 colour or
// its column value's bits; nDotV the floats' bits (-1: a splat); ids the particle index + 1 (0:
// background); depth reversed (near / w, 0 far away); normals the view-space normals packed as
// RGB10A2 words (n * 0.5 + 0.5; empty when not wanted).
struct GBufferLayers {
    int width = 0, height = 0;
    std::vector<std::uint32_t> words, nDotV, ids, normals;
    std::vector<float> depth;
};

} // namespace glyphcast::view
