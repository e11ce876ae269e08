#pragma once

#include "renderer/data/ParticleSet.h"

#include <cstdint>
#include <string>

namespace glyphcast::data {

// Deterministic analogues of the excerpt's data sets (Table 7), in Angstrom, built from a
// jittered fcc aluminium crystal (a = 4.05, atom radius 1.43 so neighbours touch):
//   crack:    a slab (aspect : 1 : 0.5) with a wedge-shaped crack from its top face (D2, D3)
//   ablation: a slab with a hemispherical crater under an expanding plume of ejected atoms,
//             two types (crystal, plume) (D1, D4)
//   random:   uniformly random positions in a cube at the crystal's density, 4 types (D5)
//   fcc:      a cube of jittered fcc crystal with lattice constant 1 and touching spheres
//             (radius 1 / (2 sqrt 2)), whose one-pixel gaps show deeper layers: the data set of
//             the ParaView comparison (docs/BENCHMARKS.md) and the moving-camera culling tests
//   liquid:   a dense molecular liquid: no order, water's atom density, four types (O, H, C, N)
//             at their van der Waals radii, each particle's radius spread by +-10%
// Exactly `count` particles; the same (kind, count, seed, aspect) always gives the same set.
struct SyntheticParams {
    std::string kind = "crack";
    std::uint64_t count = 1'000'000;
    std::uint64_t seed = 1;
    double aspect = 2.0;  // crack: slab width over height
};

// Throws DataError for an unknown kind or a count that would not fit in memory.
ParticleSet generateSynthetic(const SyntheticParams& params);

// Whether `kind` names a synthetic set; the error that lists them when it does not.
bool isSyntheticKind(const std::string& kind);
inline constexpr const char* kUnknownSyntheticKind = "unknown synthetic data set (known: crack, ablation, random, fcc, liquid)";

inline constexpr float kAluminiumLattice = 4.05f;
inline constexpr float kAluminiumRadius = 1.43f;
inline constexpr float kFccTouchingRadius = 0.353553f;  // 1 / (2 sqrt 2): neighbours touch
inline constexpr double kFccJitter = 0.05;              // gaussian sigma, in lattice constants

} // namespace glyphcast::data