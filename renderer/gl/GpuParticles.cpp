#include "renderer/gl/GpuParticles.h"

#include <array>

namespace glyphcast {
namespace {

template <class T>
gl::Buffer upload(const ParticleArray<T>& v, std::size_t& bytes) {
    if (v.empty()) return {};
    const auto size = static_cast<GLsizeiptr>(v.size() * sizeof(T));
    bytes += static_cast<std::size_t>(size);
    return gl::makeBuffer(v.data(), size);
}

} // namespace

GpuParticles::GpuParticles(const ParticleSet& set) : count_(set.size()) {
    set.checkInvariants();
    positions_ = upload(set.positions, gpuBytes_);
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

} // namespace glyphcast
