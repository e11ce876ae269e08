#pragma once

#include "renderer/data/CellGrid.h"
#include "renderer/data/ParticleSet.h"

#include <optional>
#include <string_view>

namespace glyphcast::data {

// How a Scene keeps particle positions: float32 (12 B a particle), or 16-bit offsets on a
// lattice per grid block (6 B, plus 28 B a block of up to 128 particles).
enum class PositionStorage { Float, Quantized16 };
std::string_view positionStorageName(PositionStorage s);                 // "float" | "16bit"
std::optional<PositionStorage> parsePositionStorage(std::string_view name);  // the same names

// The lattice for centres in [lo, hi] (one axis at a time): the smallest power-of-two step that
// spans the range in 65535 steps and is no finer than float resolution at these magnitudes
// (so every lattice point is a float), and lo rounded down to a multiple of it.
QuantBox latticeFor(glm::vec3 lo, glm::vec3 hi);

struct QuantizeReport {
    double largestError = 0;          // largest distance a centre moved, in the set's units
    double largestErrorInRadii = 0;   // largest distance a centre moved over that particle's radius
};

// One run of particles [first, last) of `set` (float positions) onto latticeFor(their box):
// writes their offsets to offsets[first, last), widens `report`, and returns the lattice and, in
// `movedLo`/`movedHi`, the box of the moved centres. What quantizePositions does a block at a time.
QuantBox quantizeRun(const ParticleSet& set, std::size_t first, std::size_t last, glm::u16vec3* offsets, QuantizeReport& report, glm::vec3& movedLo,
                     glm::vec3& movedHi);

// Puts each of grid's blocks on its own lattice (latticeFor of its centres), moves the centres to
// their nearest lattice points, refits grid's cell and block boxes to the moved centres (culling
// stays conservative), and replaces set's float positions by the 16-bit offsets (the float
// array is freed). `set` must be the one `grid` was built from, with float positions.
QuantizeReport quantizePositions(ParticleSet& set, CellGrid& grid);

} // namespace glyphcast::data