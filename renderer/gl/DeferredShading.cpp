#include "renderer/gl/DeferredShading.h"

#include "renderer/view/ShadingModel.h"
#include "renderer/gl/ShaderProgram.h"

namespace glyphcast::gl {

DeferredShading::DeferredShading()
    : program_(gl::buildProgram({"fullscreen.vert", "shade.frag"}, view::shading::glslDefines())), view_(program_.id()),
      background_(glGetUniformLocation(program_.id(), "uBackground")), highlight_(glGetUniformLocation(program_.id(), "uHighlight")),
      column_(glGetUniformLocation(program_.id(), "uColumn")), map_(glGetUniformLocation(program_.id(), "uMap")),
      range_(glGetUniformLocation(program_.id(), "uRange")), vao_(gl::VertexArray::create()) {}

void DeferredShading::run(GBuffer& target, const view::ViewParams& view, const Settings& s) {
    target.bindForShading();
    view_.set(view, 0.0f);
    const GLuint p = program_.id();
    glProgramUniform3f(p, background_, s.background.r, s.background.g, s.background.b);
    glProgramUniform2ui(p, highlight_, s.highlight[0], s.highlight[1]);
    glProgramUniform1i(p, column_, s.column);
    glProgramUniform1i(p, map_, static_cast<GLint>(s.map));
    glProgramUniform2f(p, range_, s.range.x, s.range.y);
    glUseProgram(program_.id());
    glBindTextureUnit(0, target.words());
    glBindTextureUnit(1, target.nDotV());
    glBindTextureUnit(2, target.ids());
    glDisable(GL_DEPTH_TEST);
    glBindVertexArray(vao_.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
}

} // namespace glyphcast::gl