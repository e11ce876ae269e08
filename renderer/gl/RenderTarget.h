#pragma once

#include "renderer/Image.h"
#include "renderer/gl/GlObjects.h"

#include <glm/vec4.hpp>

namespace glyphcast {

// An offscreen framebuffer: RGBA8 colour and a 32-bit float depth buffer used reversed
// (cleared to 0, GL_GREATER). Render thread only.
class RenderTarget {
public:
    RenderTarget(int width, int height);  // throws GlError when the FBO is incomplete

    int width() const { return width_; }
    int height() const { return height_; }
    GLuint framebuffer() const { return fbo_.id(); }
    GLuint depthTexture() const { return depth_.id(); }

    void bindAndClear(const glm::vec4& background);

    // Reads the colour back (flipped to top-down rows); with `nearPlane` > 0 also the depth,
    // converted to view distance (near / depth).
    Image read(float nearPlane = 0.0f) const;

private:
    int width_, height_;
    gl::Texture2D colour_, depth_;
    gl::Framebuffer fbo_;
};

} // namespace glyphcast
