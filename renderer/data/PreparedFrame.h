#pragma once

#include "renderer/data/CellGrid.h"
#include "renderer/data/ParticleSet.h"
#include "renderer/data/Quantize.h"

#include <glm/vec3.hpp>

namespace glyphcast::data {

// A timestep made ready for a Scene (gl::Scene) away from the render thread: non-finite
// particles dropped, sorted into its grid, its positions quantized if asked. What is left for
// the render thread is the upload.
struct PreparedFrame {
    ParticleSet set;
    CellGrid grid;
    QuantizeReport quantization;
    // Host bytes: the particle arrays, the block boxes and the cells (what gl::Scene::hostBytes
    // counts once it holds them).
    std::size_t hostBytes() const { return set.hostBytes() + grid.blocks().size() * sizeof(BlockBox) + grid.cells().size() * sizeof(GridCell); }
};

// The most particles a scene holds: glyph lists, the id buffer and the owner bitset hold
// particle indices as 32 bits, and id 0 means "no glyph".
inline constexpr std::uint64_t kMaxSceneParticles = 0xfffffffeull;

// Drops the non-finite particles of `set` (float positions) and checks it fits a scene; throws
// std::length_error when it does not.
void checkSceneSize(ParticleSet& set);

// `threads` builds the grid (0: the machine's hardware threads).
PreparedFrame prepareFrame(ParticleSet set, glm::ivec3 gridResolution, PositionStorage positions, unsigned threads = 0);

} // namespace glyphcast::data
