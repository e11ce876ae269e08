#include "renderer/gl/ViewUniforms.h"

#include <glm/gtc/type_ptr.hpp>

namespace glyphcast::gl {

ViewUniforms::ViewUniforms(GLuint program)
    : program_(program), eyeHigh_(glGetUniformLocation(program, "uEyeHigh")), eyeLow_(glGetUniformLocation(program, "uEyeLow")),
      rotation_(glGetUniformLocation(program, "uViewRotation")), projScale_(glGetUniformLocation(program, "uProjScale")),
      viewport_(glGetUniformLocation(program, "uViewport")), near_(glGetUniformLocation(program, "uNear")),
      splat_(glGetUniformLocation(program, "uSplatThreshold")), clipCount_(glGetUniformLocation(program, "uClipCount")),
      clipCap_(glGetUniformLocation(program, "uClipCap")), clipScene_(glGetUniformLocation(program, "uClipScene")),
      clipView_(glGetUniformLocation(program, "uClipView")) {}

void ViewUniforms::set(const view::ViewParams& v, float splat) const {
    glProgramUniform3fv(program_, eyeHigh_, 1, glm::value_ptr(v.eyeHigh));
    glProgramUniform3fv(program_, eyeLow_, 1, glm::value_ptr(v.eyeLow));
    glProgramUniformMatrix3fv(program_, rotation_, 1, GL_FALSE, glm::value_ptr(v.viewRotation));
    glProgramUniform2fv(program_, projScale_, 1, glm::value_ptr(v.projScale));
    glProgramUniform2f(program_, viewport_, static_cast<float>(v.viewport.x), static_cast<float>(v.viewport.y));
    glProgramUniform1f(program_, near_, v.nearPlane);
    glProgramUniform1f(program_, splat_, splat);
    glProgramUniform1i(program_, clipCount_, v.clipCount);
    glProgramUniform1i(program_, clipCap_, v.clipCap ? 1 : 0);
    glProgramUniform4fv(program_, clipScene_, static_cast<GLsizei>(v.clipScene.size()), glm::value_ptr(v.clipScene[0]));
    glProgramUniform4fv(program_, clipView_, static_cast<GLsizei>(v.clipView.size()), glm::value_ptr(v.clipView[0]));
}

} // namespace glyphcast::gl