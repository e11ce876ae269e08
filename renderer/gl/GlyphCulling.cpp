#include "renderer/gl/GlyphCulling.h"

#include "renderer/view/ShadingModel.h"
#include "renderer/gl/Dispatch.h"
#include "renderer/gl/ShaderProgram.h"

namespace glyphcast::gl {

GlyphCulling::GlyphCulling()
    : program_("cull.comp"), testView_(glGetUniformLocation(program_.id(), "uTestView")), testHzb_(glGetUniformLocation(program_.id(), "uTestHzb")),
      ownersOnly_(glGetUniformLocation(program_.id(), "uOwnersOnly")),
      nearMissRadii_(glGetUniformLocation(program_.id(), "uNearMissRadii")), nearMissCapacity_(glGetUniformLocation(program_.id(), "uNearMissCapacity")),
      capacity_(glGetUniformLocation(program_.id(), "uCapacity")),
      recullProgram_(gl::buildProgram({"recull.comp"}, view::shading::glslDefines())), recullView_(recullProgram_.id()),
      recullCount_(glGetUniformLocation(recullProgram_.id(), "uCount")), recullFirst_(glGetUniformLocation(recullProgram_.id(), "uFirst")),
      recullNearMissRadii_(glGetUniformLocation(recullProgram_.id(), "uNearMissRadii")),
      recullNearMissCapacity_(glGetUniformLocation(recullProgram_.id(), "uNearMissCapacity")) {}

void GlyphCulling::bindNearMisses(GLuint program, GLint radii, GLint capacity, GlyphList* nearMisses, float nearMissRadii, const GlyphList& fallback) {
    glProgramUniform1f(program, radii, nearMisses ? nearMissRadii : 0.0f);
    glProgramUniform1ui(program, capacity, nearMisses ? static_cast<GLuint>(nearMisses->capacity()) : 0u);
    const GlyphList& list = nearMisses ? *nearMisses : fallback;  // bound, never written without a list
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 15, list.command());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 14, list.glyphs());
}

void GlyphCulling::recull(const GlyphList& in, std::size_t count, const view::ViewParams& view, float splatThresholdPx, const DepthPyramid& hzb, GlyphList& out,
                          GlyphList* nearMisses, float nearMissRadii) {
    out.reset();
    if (count == 0) return;
    const GLuint p = recullProgram_.id();
    recullView_.set(view, splatThresholdPx);
    hzb.bindFor(p);
    glProgramUniform1ui(p, recullCount_, static_cast<GLuint>(count));
    glUseProgram(p);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, in.glyphs());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, out.glyphs());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, out.command());
    bindNearMisses(p, recullNearMissRadii_, recullNearMissCapacity_, nearMisses, nearMissRadii, out);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    gl::dispatchSliced(count, 128, [&](GLuint first) { glProgramUniform1ui(p, recullFirst_, first); });
    glMemoryBarrier(GL_VERTEX_ATTRIB_ARRAY_BARRIER_BIT | GL_COMMAND_BARRIER_BIT | GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
}

void GlyphCulling::run(const GpuParticles& particles, GLuint blockBoxes, const std::vector<ParticleRange>& ranges, const view::ViewParams& view,
                       const Settings& settings, GlyphList& out) {
    glProgramUniform1i(program_.id(), testView_, settings.testView);
    glProgramUniform1i(program_.id(), testHzb_, settings.testHzb);
    glProgramUniform1i(program_.id(), ownersOnly_, settings.ownersOnly && settings.ownerBits != 0);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 8, out.glyphs());
    glProgramUniform1ui(program_.id(), capacity_, static_cast<GLuint>(out.capacity()));
    bindNearMisses(program_.id(), nearMissRadii_, nearMissCapacity_, settings.testHzb ? settings.nearMisses : nullptr, settings.nearMissRadii, out);
    ParticleWalk::Settings walk;
    walk.hzb = settings.hzb;
    walk.testBlocks = settings.testHzb;
    walk.ownerBits = settings.ownerBits;
    walk.colourByScalar = settings.colourByScalar;
    walk.splatThresholdPx = settings.splatThresholdPx;
    walk.chunkParticles = settings.chunkParticles;
    walk_.run(program_, particles, blockBoxes, ranges, view, walk, out.command());
}

} // namespace glyphcast::gl