#include "renderer/gl/OccluderUpdate.h"

#include "renderer/gl/ShaderProgram.h"

#include <algorithm>

namespace glyphcast {

OccluderUpdate::OccluderUpdate()
    : owners_(gl::buildProgram({"owners.comp"})), compact_(gl::buildProgram({"occluders.comp"})),
      count_(glGetUniformLocation(compact_.id(), "uCount")), first_(glGetUniformLocation(compact_.id(), "uFirst")) {}

void OccluderUpdate::run(const GBuffer& gbuffer, const GlyphList& frame, std::size_t drawn, GlyphList& occluders) {
    occluders.reserve(std::max<std::size_t>(drawn, 1));
    occluders.reset();
    if (drawn == 0) return;
    if (drawn > flagCapacity_) {
        flagCapacity_ = std::max(drawn, frame.capacity());
        flags_ = gl::makeBuffer(nullptr, static_cast<GLsizeiptr>(flagCapacity_ * sizeof(std::uint32_t)));
        const std::uint32_t zero = 0;
        glClearNamedBufferData(flags_.id(), GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    }
    glUseProgram(owners_.id());
    glBindTextureUnit(0, gbuffer.ids());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, flags_.id());
    glDispatchCompute(static_cast<GLuint>((gbuffer.width() + 15) / 16), static_cast<GLuint>((gbuffer.height() + 15) / 16), 1);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);

    glProgramUniform1ui(compact_.id(), count_, static_cast<GLuint>(drawn));
    glUseProgram(compact_.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, flags_.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, frame.glyphs());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, occluders.glyphs());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, occluders.command());
    constexpr std::size_t kGroupSize = 128, kMaxGroups = 65535;
    for (std::size_t first = 0; first < drawn; first += kGroupSize * kMaxGroups) {
        glProgramUniform1ui(compact_.id(), first_, static_cast<GLuint>(first));
        glDispatchCompute(static_cast<GLuint>(std::min(kMaxGroups, (drawn - first + kGroupSize - 1) / kGroupSize)), 1, 1);
    }
    glMemoryBarrier(GL_VERTEX_ATTRIB_ARRAY_BARRIER_BIT | GL_COMMAND_BARRIER_BIT | GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
}

} // namespace glyphcast
