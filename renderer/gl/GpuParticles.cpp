#include "renderer/gl/GpuParticles.h"

#include <array>

namespace glyphcast {
namespace {

template <class T>
gl::Buffer upload(const ParticleArray<T>& v, std::size_t& bytes) {
    if (v.empty()) return {};
    const auto size = static_cast<GLsizeiptr>(v.size() * sizeof(T));
    bytes += static_cast<std::size_t>(size);
    // Shaders read the byte-sized arrays as 32-bit words: pad the storage to whole words.
    gl::Buffer b = gl::makeBuffer(nullptr, (size + 3) / 4 * 4, GL_DYNAMIC_STORAGE_BIT);
    glNamedBufferSubData(b.id(), 0, size, v.data());
    return b;
}

template <class T>
void updateRange(GLuint buffer, const ParticleArray<T>& v, std::size_t begin, std::size_t count) {
    if (buffer && count > 0)
        glNamedBufferSubData(buffer, static_cast<GLintptr>(begin * sizeof(T)), static_cast<GLsizeiptr>(count * sizeof(T)), v.data() + begin);
}

} // namespace

GpuParticles::GpuParticles(const ParticleSet& set) : count_(set.size()) {
    set.checkInvariants();
    if (set.isQuantized()) {
        static_assert(sizeof(glm::u16vec3) == 6 && sizeof(QuantBox) == 24, "the GPU reads 3 halfwords a particle, 6 floats a lattice");
        positions_ = upload(set.quantized.offsets, gpuBytes_);
        lattices_ = gl::makeBuffer(set.quantized.boxes.data(), static_cast<GLsizeiptr>(set.quantized.boxes.size() * sizeof(QuantBox)));
        gpuBytes_ += set.quantized.boxes.size() * sizeof(QuantBox);
    } else {
        positions_ = upload(set.positions, gpuBytes_);
    }
    types_ = upload(set.typeIds, gpuBytes_);
    radii_ = upload(set.radii, gpuBytes_);
    colours_ = upload(set.colours, gpuBytes_);
    if (set.attribute) {
        scalar_ = upload(set.attribute->values, gpuBytes_);
        scalarRange_ = {set.attribute->min, set.attribute->max};
    }
    std::array<glm::vec4, 256> table{};
    for (std::size_t t = 0; t < set.types.size(); ++t) {
        const ParticleType& type = set.types[t];
        table[t] = glm::vec4(glm::vec3(type.colour) / 255.0f, type.radius);
    }
    typeTable_ = gl::makeBuffer(table.data(), sizeof table);
}

void GpuParticles::update(const ParticleSet& set, std::size_t begin, std::size_t count) {
    if (set.isQuantized()) updateRange(positions_.id(), set.quantized.offsets, begin, count);
    else updateRange(positions_.id(), set.positions, begin, count);
    updateRange(types_.id(), set.typeIds, begin, count);
    updateRange(radii_.id(), set.radii, begin, count);
    updateRange(colours_.id(), set.colours, begin, count);
    if (set.attribute) updateRange(scalar_.id(), set.attribute->values, begin, count);
}

} // namespace glyphcast
