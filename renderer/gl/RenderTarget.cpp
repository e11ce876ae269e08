#include "renderer/gl/RenderTarget.h"

#include "renderer/gl/GlError.h"

#include <cstring>
#include <limits>

namespace glyphcast {

RenderTarget::RenderTarget(int width, int height) : width_(width), height_(height) {
    GLint maxSize = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
    if (width <= 0 || height <= 0 || width > maxSize || height > maxSize)
        throw GlError("render size " + std::to_string(width) + "x" + std::to_string(height) + " is outside 1.." + std::to_string(maxSize));
    colour_ = gl::Texture2D::create();
    glTextureStorage2D(colour_.id(), 1, GL_RGBA8, width, height);
    depth_ = gl::Texture2D::create();
    glTextureStorage2D(depth_.id(), 1, GL_DEPTH_COMPONENT32F, width, height);
    fbo_ = gl::Framebuffer::create();
    glNamedFramebufferTexture(fbo_.id(), GL_COLOR_ATTACHMENT0, colour_.id(), 0);
    glNamedFramebufferTexture(fbo_.id(), GL_DEPTH_ATTACHMENT, depth_.id(), 0);
    if (glCheckNamedFramebufferStatus(fbo_.id(), GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        throw GlError("offscreen framebuffer is incomplete");
}

void RenderTarget::bindAndClear(const glm::vec4& background) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    glViewport(0, 0, width_, height_);
    glClearNamedFramebufferfv(fbo_.id(), GL_COLOR, 0, &background.x);
    const float zero = 0.0f;
    glClearNamedFramebufferfv(fbo_.id(), GL_DEPTH, 0, &zero);
}

Image RenderTarget::read(float nearPlane) const {
    Image image;
    image.width = width_;
    image.height = height_;
    const std::size_t rowBytes = static_cast<std::size_t>(width_) * 4;
    std::vector<std::uint8_t> bottomUp(rowBytes * static_cast<std::size_t>(height_));
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_.id());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, bottomUp.data());
    image.rgba.resize(bottomUp.size());
    for (int y = 0; y < height_; ++y)
        std::memcpy(image.rgba.data() + rowBytes * static_cast<std::size_t>(y), bottomUp.data() + rowBytes * static_cast<std::size_t>(height_ - 1 - y), rowBytes);
    if (nearPlane > 0.0f) {
        const std::size_t pixels = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
        std::vector<float> depth(pixels);
        glReadPixels(0, 0, width_, height_, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data());
        image.viewDepth.resize(pixels);
        for (int y = 0; y < height_; ++y)
            for (int x = 0; x < width_; ++x) {
                const float d = depth[static_cast<std::size_t>(height_ - 1 - y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)];
                image.viewDepth[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)] =
                    d > 0.0f ? nearPlane / d : std::numeric_limits<float>::infinity();
            }
    }
    return image;
}

} // namespace glyphcast
