#pragma once

#include "renderer/view/ViewParams.h"
#include "renderer/gl/GBuffer.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/ViewUniforms.h"

#include <glm/vec3.hpp>

namespace glyphcast::gl {

// Stage 4.2: one full-screen pass that shades the G-buffer (splats with the disc-mean shade).
// Render thread only.
class DeferredShading {
public:
    DeferredShading();  // throws GlError
    void run(GBuffer& target, const view::ViewParams& view, const glm::vec3& background);

private:
    gl::Program program_;
    ViewUniforms view_;
    GLint background_;
    gl::VertexArray vao_;
};

} // namespace glyphcast::gl