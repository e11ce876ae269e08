#include "renderer/gl/DeferredShading.h"

#include "renderer/view/ShadingModel.h"
#include "renderer/gl/ShaderProgram.h"

namespace glyphcast::gl {

DeferredShading::DeferredShading()
    : program_(gl::buildProgram({"fullscreen.vert", "shade.frag"}, view::shading::glslDefines())), view_(program_.id()),
      background_(glGetUniformLocation(program_.id(), "uBackground")), highlight_(glGetUniformLocation(program_.id(), "uHighlight")),
      column_(glGetUniformLocation(program_.id(), "uColumn")), map_(glGetUniformLocation(program_.id(), "uMap")),
      range_(glGetUniformLocation(program_.id(), "uRange")), ao_(glGetUniformLocation(program_.id(), "uAo")),
      aoRadius_(glGetUniformLocation(program_.id(), "uAoRadius")), vao_(gl::VertexArray::create()) {
    aoProgram_ = gl::buildProgram({"fullscreen.vert", "ao.frag"}, view::shading::glslDefines());
    aoView_ = ViewUniforms(aoProgram_.id());
    aoReach_ = glGetUniformLocation(aoProgram_.id(), "uAoRadius");
    outlineProgram_ = gl::buildProgram({"outline.vert", "outline.frag"}, view::shading::glslDefines());
    outlineView_ = ViewUniforms(outlineProgram_.id());
    outlineColour_ = glGetUniformLocation(outlineProgram_.id(), "uColour");
    outlineVao_ = gl::VertexArray::create();
    const std::uint32_t zero = 0;
    splatShown_ = gl::makeBuffer(&zero, sizeof zero, GL_DYNAMIC_STORAGE_BIT);
}

bool DeferredShading::splatsShown() const {
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    std::uint32_t shown = 0;
    glGetNamedBufferSubData(splatShown_.id(), 0, sizeof shown, &shown);
    return shown != 0;
}

void DeferredShading::run(GBuffer& target, const view::ViewParams& view, const Settings& s) {
    const bool ao = s.aoRadius > 0.0f;
    glDisable(GL_DEPTH_TEST);
    glBindVertexArray(vao_.id());
    if (ao) {
        target.bindForOcclusion();
        aoView_.set(view, 0.0f);
        glProgramUniform1f(aoProgram_.id(), aoReach_, s.aoRadius);
        glUseProgram(aoProgram_.id());
        glBindTextureUnit(0, target.depth());
        glBindTextureUnit(1, target.normals());
        glBindTextureUnit(2, target.ids());
        glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    target.bindForShading();
    view_.set(view, 0.0f);
    const GLuint p = program_.id();
    glProgramUniform3f(p, background_, s.background.r, s.background.g, s.background.b);
    glProgramUniform2ui(p, highlight_, s.highlight[0], s.highlight[1]);
    glProgramUniform1i(p, column_, s.column);
    glProgramUniform1i(p, map_, static_cast<GLint>(s.map));
    glProgramUniform2f(p, range_, s.range.x, s.range.y);
    glProgramUniform1i(p, ao_, ao ? 1 : 0);
    glProgramUniform1f(p, aoRadius_, s.aoRadius);
    const std::uint32_t zero = 0;
    glNamedBufferSubData(splatShown_.id(), 0, sizeof zero, &zero);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, splatShown_.id());
    glUseProgram(program_.id());
    glBindTextureUnit(0, target.words());
    glBindTextureUnit(1, target.nDotV());
    glBindTextureUnit(2, target.ids());
    glBindTextureUnit(3, target.occlusion());
    glBindTextureUnit(4, target.depth());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    if (!s.outline.empty()) drawOutline(target, view, s);
    glBindVertexArray(0);
}

void DeferredShading::drawOutline(GBuffer& target, const view::ViewParams& view, const Settings& s) {
    const GLsizeiptr bytes = static_cast<GLsizeiptr>(s.outline.size() * sizeof(glm::vec3));
    if (s.outline.size() > outlineCapacity_) {
        outlineVertices_ = gl::makeBuffer(nullptr, bytes, GL_DYNAMIC_STORAGE_BIT);
        outlineCapacity_ = s.outline.size();
        glVertexArrayVertexBuffer(outlineVao_.id(), 0, outlineVertices_.id(), 0, sizeof(glm::vec3));
        glEnableVertexArrayAttrib(outlineVao_.id(), 0);
        glVertexArrayAttribFormat(outlineVao_.id(), 0, 3, GL_FLOAT, GL_FALSE, 0);
        glVertexArrayAttribBinding(outlineVao_.id(), 0, 0);
    }
    glNamedBufferSubData(outlineVertices_.id(), 0, bytes, s.outline.data());
    outlineView_.set(view, 0.0f);
    glProgramUniform3f(outlineProgram_.id(), outlineColour_, s.outlineColour.r, s.outlineColour.g, s.outlineColour.b);
    glUseProgram(outlineProgram_.id());
    glBindTextureUnit(4, target.depth());
    glBindVertexArray(outlineVao_.id());
    glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(s.outline.size()));
}

} // namespace glyphcast::gl