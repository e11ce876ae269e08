#include "renderer/gl/GBuffer.h"

#include "renderer/gl/GlError.h"

#include <cstring>
#include <limits>

namespace glyphcast::gl {
namespace {

gl::Texture2D makeTexture(GLenum format, int w, int h) {
    gl::Texture2D t = gl::Texture2D::create();
    glTextureStorage2D(t.id(), 1, format, w, h);
    glTextureParameteri(t.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);  // integer textures need it
    glTextureParameteri(t.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    return t;
}

void requireComplete(GLuint fbo, const char* what) {
    if (glCheckNamedFramebufferStatus(fbo, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        throw GlError(std::string("the ") + what + " framebuffer is incomplete");
}

template <class T>
std::vector<T> flipRows(const std::vector<T>& bottomUp, int w, int h, int channels) {
    std::vector<T> out(bottomUp.size());
    const std::size_t row = static_cast<std::size_t>(w) * static_cast<std::size_t>(channels);
    for (int y = 0; y < h; ++y)
        std::memcpy(out.data() + row * static_cast<std::size_t>(y), bottomUp.data() + row * static_cast<std::size_t>(h - 1 - y), row * sizeof(T));
    return out;
}

} // namespace

GBuffer::GBuffer(int width, int height) : width_(width), height_(height) {
    GLint maxSize = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
    if (width <= 0 || height <= 0 || width > maxSize || height > maxSize)
        throw GlError("render size " + std::to_string(width) + "x" + std::to_string(height) + " is outside 1.." + std::to_string(maxSize));
    words_ = makeTexture(GL_R32UI, width, height);
    nDotV_ = makeTexture(GL_R32F, width, height);
    ids_ = makeTexture(GL_R32UI, width, height);
    depth_ = makeTexture(GL_DEPTH_COMPONENT32F, width, height);
    colour_ = makeTexture(GL_RGBA8, width, height);
    normals_ = makeTexture(GL_RGB10_A2, width, height);
    occlusion_ = makeTexture(GL_R8, width, height);

    gbuffer_ = gl::Framebuffer::create();
    glNamedFramebufferTexture(gbuffer_.id(), GL_COLOR_ATTACHMENT0, words_.id(), 0);
    glNamedFramebufferTexture(gbuffer_.id(), GL_COLOR_ATTACHMENT1, nDotV_.id(), 0);
    glNamedFramebufferTexture(gbuffer_.id(), GL_COLOR_ATTACHMENT2, ids_.id(), 0);
    glNamedFramebufferTexture(gbuffer_.id(), GL_COLOR_ATTACHMENT3, normals_.id(), 0);
    glNamedFramebufferTexture(gbuffer_.id(), GL_DEPTH_ATTACHMENT, depth_.id(), 0);
    const GLenum buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
    glNamedFramebufferDrawBuffers(gbuffer_.id(), 3, buffers);
    requireComplete(gbuffer_.id(), "G-buffer");

    shaded_ = gl::Framebuffer::create();
    glNamedFramebufferTexture(shaded_.id(), GL_COLOR_ATTACHMENT0, colour_.id(), 0);
    requireComplete(shaded_.id(), "shading");

    occluded_ = gl::Framebuffer::create();
    glNamedFramebufferTexture(occluded_.id(), GL_COLOR_ATTACHMENT0, occlusion_.id(), 0);
    requireComplete(occluded_.id(), "ambient occlusion");
}

void GBuffer::setNormals(bool on) {
    if (on == normalsOn_) return;
    normalsOn_ = on;
    // Off, the glyph shaders' normal output goes nowhere: no cost for frames without occlusion.
    const GLenum buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2, GL_COLOR_ATTACHMENT3};
    glNamedFramebufferDrawBuffers(gbuffer_.id(), on ? 4 : 3, buffers);
}

void GBuffer::bindForOcclusion() {
    glBindFramebuffer(GL_FRAMEBUFFER, occluded_.id());
    glViewport(0, 0, width_, height_);
}

void GBuffer::bindForGlyphs(bool clear) {
    glBindFramebuffer(GL_FRAMEBUFFER, gbuffer_.id());
    glViewport(0, 0, width_, height_);
    if (!clear) return;
    const float zeros[4] = {0, 0, 0, 0};
    const GLuint none[4] = {0, 0, 0, 0};
    glClearNamedFramebufferuiv(gbuffer_.id(), GL_COLOR, 0, none);
    glClearNamedFramebufferfv(gbuffer_.id(), GL_COLOR, 1, zeros);
    glClearNamedFramebufferuiv(gbuffer_.id(), GL_COLOR, 2, none);
    glClearNamedFramebufferfv(gbuffer_.id(), GL_DEPTH, 0, zeros);
}

void GBuffer::bindForShading() {
    glBindFramebuffer(GL_FRAMEBUFFER, shaded_.id());
    glViewport(0, 0, width_, height_);
}

view::Image GBuffer::read(float nearPlane) const {
    view::Image image;
    image.width = width_;
    image.height = height_;
    const std::size_t pixels = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
    std::vector<std::uint8_t> rgba(pixels * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glGetTextureImage(colour_.id(), 0, GL_RGBA, GL_UNSIGNED_BYTE, static_cast<GLsizei>(rgba.size()), rgba.data());
    image.rgba = flipRows(rgba, width_, height_, 4);
    if (nearPlane > 0.0f) {
        std::vector<float> depth(pixels);
        glGetTextureImage(depth_.id(), 0, GL_DEPTH_COMPONENT, GL_FLOAT, static_cast<GLsizei>(depth.size() * sizeof(float)), depth.data());
        image.viewDepth = flipRows(depth, width_, height_, 1);
        const std::vector<std::uint32_t> ids = readIds();
        for (std::size_t i = 0; i < pixels; ++i)
            image.viewDepth[i] = ids[i] != 0 && image.viewDepth[i] > 0.0f ? nearPlane / image.viewDepth[i] : std::numeric_limits<float>::infinity();
    }
    return image;
}

GBufferLayers GBuffer::readLayers(bool normals) const {
    GBufferLayers l;
    l.width = width_;
    l.height = height_;
    const std::size_t pixels = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
    const auto bytes = static_cast<GLsizei>(pixels * 4);
    l.words.resize(pixels);
    l.nDotV.resize(pixels);
    l.ids.resize(pixels);
    l.depth.resize(pixels);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glGetTextureImage(words_.id(), 0, GL_RED_INTEGER, GL_UNSIGNED_INT, bytes, l.words.data());
    glGetTextureImage(nDotV_.id(), 0, GL_RED, GL_FLOAT, bytes, l.nDotV.data());
    glGetTextureImage(ids_.id(), 0, GL_RED_INTEGER, GL_UNSIGNED_INT, bytes, l.ids.data());
    glGetTextureImage(depth_.id(), 0, GL_DEPTH_COMPONENT, GL_FLOAT, bytes, l.depth.data());
    if (normals) {
        l.normals.resize(pixels);
        glGetTextureImage(normals_.id(), 0, GL_RGBA, GL_UNSIGNED_INT_2_10_10_10_REV, bytes, l.normals.data());
    }
    return l;
}

void GBuffer::writeLayers(const GBufferLayers& l) {
    const std::size_t pixels = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
    if (l.width != width_ || l.height != height_ || l.words.size() != pixels || l.nDotV.size() != pixels || l.ids.size() != pixels || l.depth.size() != pixels ||
        (!l.normals.empty() && l.normals.size() != pixels))
        throw GlError("G-buffer layers of another size");
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage2D(words_.id(), 0, 0, 0, width_, height_, GL_RED_INTEGER, GL_UNSIGNED_INT, l.words.data());
    glTextureSubImage2D(nDotV_.id(), 0, 0, 0, width_, height_, GL_RED, GL_FLOAT, l.nDotV.data());
    glTextureSubImage2D(ids_.id(), 0, 0, 0, width_, height_, GL_RED_INTEGER, GL_UNSIGNED_INT, l.ids.data());
    glTextureSubImage2D(depth_.id(), 0, 0, 0, width_, height_, GL_DEPTH_COMPONENT, GL_FLOAT, l.depth.data());
    if (!l.normals.empty()) glTextureSubImage2D(normals_.id(), 0, 0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_INT_2_10_10_10_REV, l.normals.data());
}

std::vector<std::uint32_t> GBuffer::readIds() const {
    std::vector<std::uint32_t> ids(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_));
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glGetTextureImage(ids_.id(), 0, GL_RED_INTEGER, GL_UNSIGNED_INT, static_cast<GLsizei>(ids.size() * sizeof(std::uint32_t)), ids.data());
    return flipRows(ids, width_, height_, 1);
}

std::uint32_t GBuffer::idAt(int x, int y) const {
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return 0;
    std::uint32_t id = 0;
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glGetTextureSubImage(ids_.id(), 0, x, height_ - 1 - y, 0, 1, 1, 1, GL_RED_INTEGER, GL_UNSIGNED_INT, sizeof id, &id);
    return id;
}

} // namespace glyphcast::gl