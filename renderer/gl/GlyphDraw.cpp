#include "renderer/gl/GlyphDraw.h"

#include "renderer/ShadingModel.h"
#include "renderer/gl/ShaderProgram.h"

namespace glyphcast {

GlyphDraw::GlyphDraw()
    : program_(gl::buildProgram({"glyph.vert", "glyph.frag"}, shading::glslDefines())), view_(program_.id()),
      earlyTest_(glGetUniformLocation(program_.id(), "uEarlyTest")), vao_(gl::VertexArray::create()) {
    const GLuint v = vao_.id();
    glVertexArrayAttribFormat(v, 0, 4, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribFormat(v, 1, 4, GL_UNSIGNED_BYTE, GL_TRUE, 16);
    glVertexArrayAttribIFormat(v, 2, 1, GL_UNSIGNED_INT, 20);
    for (GLuint a = 0; a < 3; ++a) {
        glVertexArrayAttribBinding(v, a, 0);
        glEnableVertexArrayAttrib(v, a);
    }
    glVertexArrayBindingDivisor(v, 0, 1);
}

void GlyphDraw::drawGlyphs(const GlyphList& list, const ViewParams& view, float splat, GLenum depthFunc, const DepthPyramid* early) {
    glDepthFunc(depthFunc);
    view_.set(view, splat);
    glProgramUniform1i(program_.id(), earlyTest_, early ? 1 : 0);
    if (early) early->bindFor(program_.id());
    glUseProgram(program_.id());
    glVertexArrayVertexBuffer(vao_.id(), 0, list.glyphs(), 0, GlyphList::kGlyphBytes);
    glBindVertexArray(vao_.id());
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, list.command());
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glEnable(GL_DEPTH_TEST);
    glDepthMask(GL_TRUE);
    glDrawArraysIndirect(GL_TRIANGLE_STRIP, nullptr);
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, 0);
    glBindVertexArray(0);
}

} // namespace glyphcast
