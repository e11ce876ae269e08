#include "renderer/gl/GlyphDraw.h"

#include "renderer/view/ShadingModel.h"
#include "renderer/gl/Device.h"
#include "renderer/gl/ShaderProgram.h"

#include <algorithm>

namespace glyphcast::gl {

GlyphDraw::GlyphDraw()
    : program_(gl::buildProgram({"glyph.vert", "glyph.frag"}, view::shading::glslDefines())),
      splatProgram_(gl::buildProgram({"splats.comp"}, view::shading::glslDefines())),
      resolveProgram_(gl::buildProgram({"fullscreen.vert", "splat_resolve.frag"})), view_(program_.id()), splatView_(splatProgram_.id()),
      earlyTest_(glGetUniformLocation(program_.id(), "uEarlyTest")), skipSplats_(glGetUniformLocation(program_.id(), "uSkipSplats")),
      points_(glGetUniformLocation(program_.id(), "uPoints")),
      splatCount_(glGetUniformLocation(splatProgram_.id(), "uCount")), splatPass_(glGetUniformLocation(splatProgram_.id(), "uPass")),
      splatGreater_(glGetUniformLocation(splatProgram_.id(), "uGreater")), resolveGreater_(glGetUniformLocation(resolveProgram_.id(), "uGreater")),
      resolveWidth_(glGetUniformLocation(resolveProgram_.id(), "uWidth")), vao_(gl::VertexArray::create()), emptyVao_(gl::VertexArray::create()),
      found_(gl::makeBuffer(nullptr, 5 * sizeof(std::uint32_t), GL_DYNAMIC_STORAGE_BIT)), groupLimit_(gl::loopingGroupLimit(gl::softwareRasterizer())) {
    const GLuint v = vao_.id();
    glVertexArrayAttribFormat(v, 0, 4, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribIFormat(v, 1, 1, GL_UNSIGNED_INT, 16);  // the glyph's word, decoded in shading
    glVertexArrayAttribIFormat(v, 2, 1, GL_UNSIGNED_INT, 20);
    for (GLuint a = 0; a < 3; ++a) {
        glVertexArrayAttribBinding(v, a, 0);
        glEnableVertexArrayAttrib(v, a);
    }
    glVertexArrayBindingDivisor(v, 0, 1);
}

std::size_t GlyphDraw::drawGlyphs(const GlyphList& list, const view::ViewParams& view, float splat, GLenum depthFunc, const DepthPyramid* early, SplatPath splats,
                                  std::size_t count, const GBuffer* gbuffer) {
    const bool computed = splats == SplatPath::Compute && gbuffer && count > 0;
    const bool points = splats == SplatPath::Points && count > 0;
    glDepthFunc(depthFunc);
    view_.set(view, splat);
    glProgramUniform1i(program_.id(), earlyTest_, early ? 1 : 0);
    glProgramUniform1i(program_.id(), skipSplats_, computed || points ? 1 : 0);
    glProgramUniform1i(program_.id(), points_, 0);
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
    if (points) {  // the splats the quads left out
        glProgramUniform1i(program_.id(), skipSplats_, 0);
        glProgramUniform1i(program_.id(), points_, 1);
        glDrawArraysInstanced(GL_POINTS, 0, 1, static_cast<GLsizei>(count));
        glProgramUniform1i(program_.id(), points_, 0);
    }
    glBindVertexArray(0);
    return computed ? computeSplats(list, view, splat, depthFunc, count, *gbuffer) : 0;
}

std::size_t GlyphDraw::computeSplats(const GlyphList& list, const view::ViewParams& view, float splat, GLenum depthFunc, std::size_t count, const GBuffer& gbuffer) {
    const std::size_t pixels = static_cast<std::size_t>(gbuffer.width()) * static_cast<std::size_t>(gbuffer.height());
    if (pixels > splatPixels_) {
        splatPixels_ = pixels;
        const std::uint32_t zero = 0;
        for (gl::Buffer* b : {&splatDepth_, &splatWinner_}) {
            *b = gl::makeBuffer(nullptr, static_cast<GLsizeiptr>(pixels * sizeof(std::uint32_t)));
            glClearNamedBufferData(b->id(), GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
        }
    }
    const bool greater = depthFunc == GL_GREATER;
    const GLuint p = splatProgram_.id();
    splatView_.set(view, splat);
    glProgramUniform1ui(p, splatCount_, static_cast<GLuint>(count));
    glProgramUniform1i(p, splatGreater_, greater ? 1 : 0);
    glUseProgram(p);
    glBindTextureUnit(0, gbuffer.depth());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, list.glyphs());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, splatDepth_.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, splatWinner_.id());
    const GLuint groups = static_cast<GLuint>(std::min(groupLimit_, (count + 63) / 64));
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, found_.id());
    const std::uint32_t empty[5] = {0, 0xffffffffu, 0xffffffffu, 0, 0};  // count, then the pixel bounds
    std::uint32_t found[5] = {};
    glNamedBufferSubData(found_.id(), 0, sizeof empty, empty);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_TEXTURE_FETCH_BARRIER_BIT);
    for (int pass = 0; pass < 2; ++pass) {
        glProgramUniform1i(p, splatPass_, pass);
        glDispatchCompute(groups, 1, 1);
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        if (pass == 0) {
            // A list without splats skips the rest (the resolve alone is a full-screen pass).
            glGetNamedBufferSubData(found_.id(), 0, sizeof found, found);
            if (found[0] == 0) return 0;
        }
    }
    // The winners into the G-buffer (bound by the caller), at their own depth.
    const GLuint r = resolveProgram_.id();
    glProgramUniform1i(r, resolveGreater_, greater ? 1 : 0);
    glProgramUniform1i(r, resolveWidth_, gbuffer.width());
    glUseProgram(r);
    glDepthFunc(GL_ALWAYS);
    glEnable(GL_SCISSOR_TEST);  // far views put their splats in a small part of the frame
    glScissor(static_cast<GLint>(found[1]), static_cast<GLint>(found[2]), static_cast<GLsizei>(found[3] - found[1] + 1),
              static_cast<GLsizei>(found[4] - found[2] + 1));
    glBindVertexArray(emptyVao_.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glDisable(GL_SCISSOR_TEST);
    glDepthFunc(depthFunc);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    return found[0];
}

} // namespace glyphcast::gl