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
      recullNearMissCapacity_(glGetUniformLocation(recullProgram_.id(), "uNearMissCapacity")), recolourProgram_(gl::buildProgram({"recolour.comp"})) {
    const GLuint p = recolourProgram_.id();
    recolourCount_ = glGetUniformLocation(p, "uCount");
    recolourFirst_ = glGetUniformLocation(p, "uFirst");
    recolourChunkBase_ = glGetUniformLocation(p, "uChunkBase");
    recolourChunkCount_ = glGetUniformLocation(p, "uChunkCount");
    recolourHasTypes_ = glGetUniformLocation(p, "uHasTypes");
    recolourHasColours_ = glGetUniformLocation(p, "uHasColours");
    recolourByScalar_ = glGetUniformLocation(p, "uColourByScalar");
    const std::uint32_t zeros[4] = {0, 0, 0, 0};
    dummy_ = gl::makeBuffer(zeros, sizeof zeros);
}

void GlyphCulling::recolour(const GpuParticles& particles, const ScalarColumn* column, GLuint typeTable, GlyphList& list, std::size_t count) {
    if (count == 0) return;
    if (column && column->count() != particles.count()) column = nullptr;
    const GLuint p = recolourProgram_.id();
    glProgramUniform1ui(p, recolourCount_, static_cast<GLuint>(count));
    glProgramUniform1i(p, recolourHasTypes_, particles.hasTypes());
    glProgramUniform1i(p, recolourHasColours_, particles.hasColours());
    glProgramUniform1i(p, recolourByScalar_, column != nullptr);
    glUseProgram(p);
    glBindBufferBase(GL_UNIFORM_BUFFER, 0, typeTable ? typeTable : particles.typeTable());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, list.glyphs());
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    for (std::size_t k = 0; k < particles.chunkCount(); ++k) {
        const std::uint64_t base = k * GpuParticles::kChunkParticles;
        glProgramUniform1ui(p, recolourChunkBase_, static_cast<GLuint>(base));
        glProgramUniform1ui(p, recolourChunkCount_, static_cast<GLuint>(std::min<std::uint64_t>(GpuParticles::kChunkParticles, particles.count() - base)));
        const GLuint types = particles.types(k), colours = particles.colours(k), scalars = column ? column->buffer(k) : 0;
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, types ? types : dummy_.id());
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, colours ? colours : dummy_.id());
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, scalars ? scalars : dummy_.id());
        gl::dispatchSliced(count, 128, [&](GLuint first) { glProgramUniform1ui(p, recolourFirst_, first); });
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    }
    glMemoryBarrier(GL_VERTEX_ATTRIB_ARRAY_BARRIER_BIT | GL_SHADER_STORAGE_BARRIER_BIT);
}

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
    walk.column = settings.column;
    walk.look = settings.look;
    walk.splatThresholdPx = settings.splatThresholdPx;
    walk.chunkParticles = settings.chunkParticles;
    walk_.run(program_, particles, blockBoxes, ranges, view, walk, out.command());
}

} // namespace glyphcast::gl