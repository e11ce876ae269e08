#pragma once

#include "renderer/view/ViewParams.h"
#include "renderer/gl/GBuffer.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/ViewUniforms.h"

#include <glm/vec3.hpp>

#include <array>
#include <cstdint>

namespace glyphcast::gl {

// Stage 4.2: one full-screen pass that shades the G-buffer (splats with the disc-mean shade).
// Render thread only.
class DeferredShading {
public:
    DeferredShading();  // throws GlError
    // `highlight`: glyph ids (particle index + 1; 0: none) drawn tinted and outlined.
    void run(GBuffer& target, const view::ViewParams& view, const glm::vec3& background, const std::array<std::uint32_t, 2>& highlight = {});

private:
    gl::Program program_;
    ViewUniforms view_;
    GLint background_, highlight_;
    gl::VertexArray vao_;
};

} // namespace glyphcast::gl