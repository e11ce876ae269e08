#pragma once

#include "renderer/data/ParticleSet.h"
#include "renderer/data/Quantize.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/Residency.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace glyphcast::gl {

// A ParticleSet resident in GPU buffers, laid out exactly as on the host (float3 positions or
// 16-bit ones with their lattices, a byte per type, optional radius and RGBA8 colour; a scalar
// column is a ScalarColumn of its own),
// plus the per-type table as a uniform buffer. Each array is held in chunks of kChunkParticles,
// a buffer each: a pass binds one chunk at a time (within the 128 MiB shader-storage binding
// limit), and a chunk's buffers are made when its first particles are sent, so a set being
// built (CellGrid::build returning its float pages as it goes) never holds its GPU copy whole
// beside its float positions. Render thread only.
class GpuParticles {
public:
    static constexpr std::uint64_t kChunkParticles = 8u << 20;

    explicit GpuParticles(const data::ParticleSet& set);  // the whole set, uploaded now
    // No buffers yet for the arrays `set` holds, positions as `storage` says: update() makes
    // and fills them (while CellGrid::build finishes cells), finish() adds the lattices and types.
    GpuParticles(const data::ParticleSet& set, data::PositionStorage storage);
    void finish(const data::ParticleSet& set);

    std::size_t count() const { return count_; }

    // Sends particles [begin, begin + count) from the host (and again in the "caching off" mode).
    void update(const data::ParticleSet& set, std::size_t begin, std::size_t count);
    std::size_t gpuBytes() const;
    bool hasTypes() const { return hasTypes_; }
    bool hasRadii() const { return hasRadii_; }
    bool hasColours() const { return hasColours_; }
    bool quantized() const { return quantized_; }
    std::size_t positionBytes() const { return quantized() ? 6 : 12; }  // per particle

    // The buffers of chunk k (particles [k kChunkParticles, (k + 1) kChunkParticles)); 0 for an
    // array the set does not hold.
    std::size_t chunkCount() const { return chunks_.size(); }
    GLuint positions(std::size_t k) const { return chunks_[k].positions.id(); }
    GLuint types(std::size_t k) const { return chunks_[k].types.id(); }
    GLuint radii(std::size_t k) const { return chunks_[k].radii.id(); }
    GLuint colours(std::size_t k) const { return chunks_[k].colours.id(); }
    GLuint typeTable() const { return typeTable_.id(); }
    GLuint lattices() const { return lattices_.id(); }  // QuantBoxes, one per grid block; 0 for float

private:
    struct Chunk {
        gl::Buffer positions, types, radii, colours;
    };
    void makeChunk(std::size_t k);
    std::size_t count_ = 0;
    std::size_t latticeBytes_ = 0;
    bool quantized_ = false, hasTypes_ = false, hasRadii_ = false, hasColours_ = false;
    std::vector<Chunk> chunks_;
    gl::Buffer typeTable_, lattices_;
};

} // namespace glyphcast::gl