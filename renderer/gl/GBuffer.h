#pragma once

#include "renderer/view/GBufferLayers.h"
#include "renderer/view/Image.h"
#include "renderer/gl/GlObjects.h"

#include <glm/vec4.hpp>

#include <cstdint>
#include <vector>

namespace glyphcast::gl {

// The G-buffer's layers on the host (renderer/view/GBufferLayers.h).
using GBufferLayers = view::GBufferLayers;

// The frame's render targets: the G-buffer written by the glyph passes (the glyph's word R32UI:
// its RGBA8 colour or its column value's bits, n.v R32F, particle id + 1 R32UI, reversed float
// depth; with normals on, the view-space normal RGB10A2, which the ambient occlusion reads), the
// ambient occlusion R8 and the shaded RGBA8 colour. Render thread only.
class GBuffer {
public:
    GBuffer(int width, int height);  // throws GlError

    int width() const { return width_; }
    int height() const { return height_; }

    // With `clear`, every target is cleared first (depth to 0, infinitely far).
    void bindForGlyphs(bool clear);
    void bindForShading();
    // Whether the glyph passes write normals (attachment 3) from the next bindForGlyphs on.
    void setNormals(bool on);
    void bindForOcclusion();

    GLuint words() const { return words_.id(); }
    GLuint nDotV() const { return nDotV_.id(); }
    GLuint ids() const { return ids_.id(); }
    GLuint depth() const { return depth_.id(); }
    GLuint normals() const { return normals_.id(); }
    GLuint occlusion() const { return occlusion_.id(); }

    // The shaded colour (rows top-down) and, with nearPlane > 0, the view distance per pixel.
    view::Image read(float nearPlane = 0.0f) const;
    // Every layer the glyph passes write (normals too with `normals`), and back: a composite
    // written here is then shaded as the renderer's own frame (FrameRenderer::shadeAgain).
    GBufferLayers readLayers(bool normals) const;
    void writeLayers(const GBufferLayers& layers);
    // The particle index + 1 per pixel (0 = background), rows top-down.
    std::vector<std::uint32_t> readIds() const;
    // The same at one pixel (x right, y down from the top left): a pick reads one texel.
    std::uint32_t idAt(int x, int y) const;

private:
    int width_, height_;
    gl::Texture2D words_, nDotV_, ids_, depth_, colour_, normals_, occlusion_;
    gl::Framebuffer gbuffer_, shaded_, occluded_;
    bool normalsOn_ = false;
};

} // namespace glyphcast::gl