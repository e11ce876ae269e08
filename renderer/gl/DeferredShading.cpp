#include "renderer/gl/DeferredShading.h"

#include "renderer/view/ShadingModel.h"
#include "renderer/gl/ShaderProgram.h"

namespace glyphcast::gl {

DeferredShading::DeferredShading()
    : program_(gl::buildProgram({"fullscreen.vert", "shade.frag"}, view::shading::glslDefines())), view_(program_.id()),
      background_(glGetUniformLocation(program_.id(), "uBackground")), highlight_(glGetUniformLocation(program_.id(), "uHighlight")),
      vao_(gl::VertexArray::create()) {}

void DeferredShading::run(GBuffer& target, const view::ViewParams& view, const glm::vec3& background, const std::array<std::uint32_t, 2>& highlight) {
    target.bindForShading();
    view_.set(view, 0.0f);
    glProgramUniform3f(program_.id(), background_, background.r, background.g, background.b);
    glProgramUniform2ui(program_.id(), highlight_, highlight[0], highlight[1]);
    glUseProgram(program_.id());
    glBindTextureUnit(0, target.albedo());
    glBindTextureUnit(1, target.nDotV());
    glBindTextureUnit(2, target.ids());
    glDisable(GL_DEPTH_TEST);
    glBindVertexArray(vao_.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
}

} // namespace glyphcast::gl