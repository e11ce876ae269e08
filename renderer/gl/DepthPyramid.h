#pragma once

#include "renderer/gl/GlObjects.h"

#include <glm/vec2.hpp>

#include <vector>

namespace glyphcast::gl {

// Stage 3: the hierarchical depth buffer of the pre-pass depth, built with compute shaders, two
// levels a pass (hzb_build.comp).
// Level 0 is padded to powers of two; every level keeps the farthest depth of the 2 x 2 texels
// below it. The levels are packed into one shader-storage buffer (see hzb.glsl for why).
// Render thread only.
class DepthPyramid {
public:
    static constexpr int kMaxLevels = 16;

    DepthPyramid();  // throws GlError

    void build(GLuint depthTexture, int width, int height);
    // Rebuilds levels 1 and up from level 0, after a pass (HoleFill) wrote nearer depths there.
    void refine();
    // Level 0 becomes the nearer of what it holds and the depth buffer (the same size as at
    // build()), then the levels above: after more glyphs were drawn into it.
    void merge(GLuint depthTexture);

    GLuint buffer() const { return buffer_.id(); }
    int maxLevel() const { return static_cast<int>(offsets_.size()) - 1; }
    const std::vector<GLint>& offsets() const { return offsets_; }
    const std::vector<glm::ivec2>& sizes() const { return sizes_; }
    std::size_t gpuBytes() const { return bytes_; }

    // Binds the buffer at binding 9 and sets hzb.glsl's uniforms in `program`.
    void bindFor(GLuint program) const;

    // One level read back (tests).
    std::vector<float> readLevel(int level) const;

private:
    void buildLevels(bool fromDepth, bool merge = false);
    gl::Program build_;  // hzb_build.comp
    gl::Buffer buffer_;
    int width_ = 0, height_ = 0;
    std::size_t bytes_ = 0;
    std::vector<GLint> offsets_;
    std::vector<glm::ivec2> sizes_;
    GLint fromDepth_, depthSize_, offset_, size_, second_, merge_;
};

} // namespace glyphcast::gl