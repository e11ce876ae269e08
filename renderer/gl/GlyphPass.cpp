#include "renderer/gl/GlyphPass.h"

#include "renderer/ShadingModel.h"
#include "renderer/gl/ShaderProgram.h"

#include <glm/gtc/type_ptr.hpp>

namespace glyphcast {
namespace {

enum Attribute : GLuint { Position = 0, Type = 1, Radius = 2, Colour = 3, Scalar = 4 };

} // namespace

GlyphPass::GlyphPass() : program_(gl::buildProgram({"sphere.vert", "sphere.frag"}, shading::glslDefines())), vao_(gl::VertexArray::create()) {
    const GLuint p = program_.id();
    uEyeHigh_ = glGetUniformLocation(p, "uEyeHigh");
    uEyeLow_ = glGetUniformLocation(p, "uEyeLow");
    uViewRotation_ = glGetUniformLocation(p, "uViewRotation");
    uProjScale_ = glGetUniformLocation(p, "uProjScale");
    uViewport_ = glGetUniformLocation(p, "uViewport");
    uNear_ = glGetUniformLocation(p, "uNear");
    uSplat_ = glGetUniformLocation(p, "uSplatThreshold");
    uColourByScalar_ = glGetUniformLocation(p, "uColourByScalar");
    uScalarRange_ = glGetUniformLocation(p, "uScalarRange");

    const GLuint v = vao_.id();
    // Binding i feeds attribute i, one element per instance.
    glVertexArrayAttribFormat(v, Position, 3, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribIFormat(v, Type, 1, GL_UNSIGNED_BYTE, 0);
    glVertexArrayAttribFormat(v, Radius, 1, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribFormat(v, Colour, 4, GL_UNSIGNED_BYTE, GL_TRUE, 0);
    glVertexArrayAttribFormat(v, Scalar, 1, GL_FLOAT, GL_FALSE, 0);
    for (GLuint a = Position; a <= Scalar; ++a) {
        glVertexArrayAttribBinding(v, a, a);
        glVertexArrayBindingDivisor(v, a, 1);
    }
}

void GlyphPass::draw(const GpuParticles& particles, const ViewParams& view, const GlyphSettings& settings, std::size_t first, std::size_t count) {
    if (count == 0) return;
    const GLuint v = vao_.id();
    auto bind = [&](Attribute a, GLuint buffer, GLsizei stride) {
        if (buffer) {
            glVertexArrayVertexBuffer(v, a, buffer, 0, stride);
            glEnableVertexArrayAttrib(v, a);
        } else {
            glDisableVertexArrayAttrib(v, a);
        }
    };
    bind(Position, particles.positions(), sizeof(glm::vec3));
    bind(Type, particles.types(), 1);
    bind(Radius, particles.radii(), sizeof(float));
    bind(Colour, particles.colours(), 4);
    bind(Scalar, particles.scalar(), sizeof(float));
    // Values a disabled array reads (current vertex attributes are context state): type 0,
    // negative radius and colour = "use the type's".
    glVertexAttribI4ui(Type, 0, 0, 0, 0);
    glVertexAttrib1f(Radius, -1.0f);
    glVertexAttrib4f(Colour, -1.0f, -1.0f, -1.0f, -1.0f);
    glVertexAttrib1f(Scalar, 0.0f);

    const GLuint p = program_.id();
    glUseProgram(p);
    glUniform3fv(uEyeHigh_, 1, glm::value_ptr(view.eyeHigh));
    glUniform3fv(uEyeLow_, 1, glm::value_ptr(view.eyeLow));
    glUniformMatrix3fv(uViewRotation_, 1, GL_FALSE, glm::value_ptr(view.viewRotation));
    glUniform2fv(uProjScale_, 1, glm::value_ptr(view.projScale));
    glUniform2f(uViewport_, static_cast<float>(view.viewport.x), static_cast<float>(view.viewport.y));
    glUniform1f(uNear_, view.nearPlane);
    glUniform1f(uSplat_, settings.splatThresholdPx);
    glUniform1i(uColourByScalar_, settings.colourByScalar && particles.hasScalar() ? 1 : 0);
    glUniform2fv(uScalarRange_, 1, glm::value_ptr(particles.scalarRange()));
    glBindBufferBase(GL_UNIFORM_BUFFER, 0, particles.typeTable());

    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glDepthMask(GL_TRUE);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glBindVertexArray(v);
    glDrawArraysInstancedBaseInstance(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(count), static_cast<GLuint>(first));
    glBindVertexArray(0);
}

} // namespace glyphcast
