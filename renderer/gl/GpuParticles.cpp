#include "renderer/gl/GpuParticles.h"

#include <algorithm>
#include <array>

namespace glyphcast::gl {
namespace {

// A buffer for `count` elements of `elementBytes`, or none. Shaders read the byte-sized arrays
// as 32-bit words: the storage is padded to whole words.
gl::Buffer allocate(bool present, std::size_t count, std::size_t elementBytes) {
    if (!present || count == 0) return {};
    return gl::makeBuffer(nullptr, static_cast<GLsizeiptr>((count * elementBytes + 3) / 4 * 4), GL_DYNAMIC_STORAGE_BIT);
}

// Particles [begin, begin + count) of `v` into `buffer`, which holds the chunk from `chunkFirst`.
template <class T>
void send(GLuint buffer, const data::ParticleArray<T>& v, std::size_t chunkFirst, std::size_t begin, std::size_t count) {
    if (buffer && count > 0)
        glNamedBufferSubData(buffer, static_cast<GLintptr>((begin - chunkFirst) * sizeof(T)), static_cast<GLsizeiptr>(count * sizeof(T)), v.data() + begin);
}

} // namespace

GpuParticles::GpuParticles(const data::ParticleSet& set) : GpuParticles(set, set.isQuantized() ? data::PositionStorage::Quantized16 : data::PositionStorage::Float) {
    update(set, 0, set.size());
    finish(set);
}

GpuParticles::GpuParticles(const data::ParticleSet& set, data::PositionStorage storage)
    : count_(set.size()), quantized_(storage == data::PositionStorage::Quantized16 && set.size() > 0), hasTypes_(!set.typeIds.empty()),
      hasRadii_(!set.radii.empty()), hasColours_(!set.colours.empty()),
      chunks_((count_ + kChunkParticles - 1) / kChunkParticles) {
    static_assert(sizeof(glm::u16vec3) == 6 && sizeof(data::QuantBox) == 24, "the GPU reads 3 halfwords a particle, 6 floats a lattice");
}

void GpuParticles::makeChunk(std::size_t k) {
    Chunk& c = chunks_[k];
    if (c.positions) return;
    const std::size_t n = std::min<std::size_t>(kChunkParticles, count_ - k * kChunkParticles);
    c.positions = allocate(true, n, positionBytes());
    c.types = allocate(hasTypes_, n, 1);
    c.radii = allocate(hasRadii_, n, sizeof(float));
    c.colours = allocate(hasColours_, n, sizeof(glm::u8vec4));
}

void GpuParticles::update(const data::ParticleSet& set, std::size_t begin, std::size_t count) {
    for (std::size_t at = begin, end = begin + count; at < end;) {
        const std::size_t k = at / kChunkParticles, first = k * kChunkParticles;
        const std::size_t n = std::min(end, first + kChunkParticles) - at;
        makeChunk(k);
        const Chunk& c = chunks_[k];
        if (set.isQuantized()) send(c.positions.id(), set.quantized.offsets, first, at, n);
        else send(c.positions.id(), set.positions, first, at, n);
        send(c.types.id(), set.typeIds, first, at, n);
        send(c.radii.id(), set.radii, first, at, n);
        send(c.colours.id(), set.colours, first, at, n);
        at += n;
    }
}

void GpuParticles::finish(const data::ParticleSet& set) {
    set.checkInvariants();
    for (std::size_t k = 0; k < chunks_.size(); ++k) makeChunk(k);  // a chunk nothing was sent to (none, normally)
    if (quantized_) {
        lattices_ = gl::makeBuffer(set.quantized.boxes.data(), static_cast<GLsizeiptr>(set.quantized.boxes.size() * sizeof(data::QuantBox)));
        latticeBytes_ = set.quantized.boxes.size() * sizeof(data::QuantBox);
    }
    std::array<glm::vec4, 256> table{};
    for (std::size_t t = 0; t < set.types.size(); ++t) {
        const data::ParticleType& type = set.types[t];
        table[t] = glm::vec4(glm::vec3(type.colour) / 255.0f, type.radius);
    }
    typeTable_ = gl::makeBuffer(table.data(), sizeof table);
}

std::size_t GpuParticles::gpuBytes() const {
    const std::size_t perParticle = positionBytes() + (hasTypes_ ? 1 : 0) + (hasRadii_ ? 4 : 0) + (hasColours_ ? 4 : 0);
    return count_ * perParticle + latticeBytes_;
}

} // namespace glyphcast::gl