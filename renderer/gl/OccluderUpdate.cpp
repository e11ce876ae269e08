#include "renderer/gl/OccluderUpdate.h"

#include "renderer/gl/Dispatch.h"
#include "renderer/gl/ShaderProgram.h"

#include <algorithm>
#include <utility>

namespace glyphcast::gl {
namespace {

constexpr std::size_t kGroupSize = 128;

template <class SetFirst>
void dispatchPerGlyph(std::size_t count, SetFirst setFirst) { gl::dispatchSliced(count, kGroupSize, setFirst); }

} // namespace

OccluderUpdate::OccluderUpdate()
    : owners_(gl::buildProgram({"owners.comp"})), compact_(gl::buildProgram({"occluders.comp"})), bitsProgram_(gl::buildProgram({"owner_bits.comp"})),
      count_(glGetUniformLocation(compact_.id(), "uCount")), first_(glGetUniformLocation(compact_.id(), "uFirst")),
      capacity_(glGetUniformLocation(compact_.id(), "uCapacity")),
      runnersUp_(glGetUniformLocation(compact_.id(), "uRunnersUp")), runnersUpCapacity_(glGetUniformLocation(compact_.id(), "uRunnersUpCapacity")),
      bitsCount_(glGetUniformLocation(bitsProgram_.id(), "uCount")), bitsFirst_(glGetUniformLocation(bitsProgram_.id(), "uFirst")),
      bitsSet_(glGetUniformLocation(bitsProgram_.id(), "uSet")) {}

void OccluderUpdate::reset(OwnerBits& owners, std::uint64_t particles) {
    const std::uint64_t words = std::max<std::uint64_t>((particles + 31) / 32, 1);
    if (particles != owners.particles || !owners.bits) {
        owners.particles = particles;
        owners.bits = gl::makeBuffer(nullptr, static_cast<GLsizeiptr>(words * sizeof(std::uint32_t)));
    }
    const std::uint32_t zero = 0;
    glClearNamedBufferData(owners.bits.id(), GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
}

void OccluderUpdate::setBits(OwnerBits& owners, const GlyphList& list, std::size_t count, bool set) {
    if (count == 0) return;
    const GLuint p = bitsProgram_.id();
    glProgramUniform1ui(p, bitsCount_, static_cast<GLuint>(count));
    glProgramUniform1i(p, bitsSet_, set ? 1 : 0);
    glUseProgram(p);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, owners.bits.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, list.glyphs());
    dispatchPerGlyph(count, [&](GLuint first) { glProgramUniform1ui(p, bitsFirst_, first); });
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
}

void OccluderUpdate::mark(OwnerBits& owners, const GlyphList& list, std::size_t count) { setBits(owners, list, count, true); }

OccluderUpdate::Counts OccluderUpdate::run(OwnerBits& owners, const GBuffer& gbuffer, std::initializer_list<Drawn> drawn, GlyphList& occluders,
                                           std::size_t occluderCount, GlyphList& spare, GlyphList* runnersUp, std::size_t maxOccluders) {
    setBits(owners, occluders, occluderCount, false);  // the bitset is all zero again

    glUseProgram(owners_.id());
    glBindTextureUnit(0, gbuffer.ids());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, owners.bits.id());
    glDispatchCompute(static_cast<GLuint>((gbuffer.width() + 15) / 16), static_cast<GLuint>((gbuffer.height() + 15) / 16), 1);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);

    std::size_t total = 0;
    for (const Drawn& d : drawn) total += d.count;
    spare.reserve(std::max<std::size_t>(maxOccluders ? std::min(total, maxOccluders) : total, 1));
    spare.reset();
    const GLuint p = compact_.id();
    glProgramUniform1ui(p, capacity_, static_cast<GLuint>(spare.capacity()));
    glUseProgram(p);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, owners.bits.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, spare.glyphs());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, spare.command());
    glProgramUniform1i(p, runnersUp_, runnersUp ? 1 : 0);
    if (runnersUp) {
        glProgramUniform1ui(p, runnersUpCapacity_, static_cast<GLuint>(runnersUp->capacity()));
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, runnersUp->glyphs());
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, runnersUp->command());
    } else {
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, spare.glyphs());  // bound, never written
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, spare.command());
    }
    for (const Drawn& d : drawn) {
        if (d.count == 0) continue;
        glProgramUniform1ui(p, count_, static_cast<GLuint>(d.count));
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, d.list->glyphs());
        dispatchPerGlyph(d.count, [&](GLuint first) { glProgramUniform1ui(p, first_, first); });
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    }
    glMemoryBarrier(GL_VERTEX_ATTRIB_ARRAY_BARRIER_BIT | GL_COMMAND_BARRIER_BIT | GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    std::swap(occluders, spare);
    Counts counts;
    const std::size_t kept = occluders.readCommand().instanceCount;
    counts.occluders = std::min(kept, occluders.capacity());
    counts.overflowed = kept > occluders.capacity();
    if (runnersUp) counts.runnersUp = std::min<std::size_t>(runnersUp->readCommand().instanceCount, runnersUp->capacity());
    return counts;
}

} // namespace glyphcast::gl