#pragma once

#include "renderer/data/ParticleSet.h"
#include "renderer/gl/GlObjects.h"

#include <cstddef>

namespace glyphcast {

// A ParticleSet resident in GPU buffers, laid out exactly as on the host (float3 positions or
// 16-bit ones with their lattices, a byte per type, optional radius, RGBA8 colour and scalar),
// plus the per-type table as a uniform buffer. Render thread only.
class GpuParticles {
public:
    explicit GpuParticles(const ParticleSet& set);

    std::size_t count() const { return count_; }

    // Re-sends particles [begin, begin + count) from the host (the "caching off" mode).
    void update(const ParticleSet& set, std::size_t begin, std::size_t count);
    std::size_t gpuBytes() const { return gpuBytes_; }
    bool hasTypes() const { return static_cast<bool>(types_); }
    bool hasRadii() const { return static_cast<bool>(radii_); }
    bool hasColours() const { return static_cast<bool>(colours_); }
    bool hasScalar() const { return static_cast<bool>(scalar_); }
    bool quantized() const { return static_cast<bool>(lattices_); }
    std::size_t positionBytes() const { return quantized() ? 6 : 12; }  // per particle
    glm::vec2 scalarRange() const { return scalarRange_; }

    GLuint positions() const { return positions_.id(); }
    GLuint types() const { return types_.id(); }
    GLuint radii() const { return radii_.id(); }
    GLuint colours() const { return colours_.id(); }
    GLuint scalar() const { return scalar_.id(); }
    GLuint typeTable() const { return typeTable_.id(); }
    GLuint lattices() const { return lattices_.id(); }  // QuantBoxes, one per grid block; 0 for float

private:
    std::size_t count_ = 0;
    std::size_t gpuBytes_ = 0;
    glm::vec2 scalarRange_{0.0f, 1.0f};
    gl::Buffer positions_, types_, radii_, colours_, scalar_, typeTable_, lattices_;
};

} // namespace glyphcast
