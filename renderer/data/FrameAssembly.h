#pragma once

// One frame of a binary trajectory (H5MD, NetCDF) made into a ParticleSet from the per-atom
// arrays its library read: what every such loader does the same way.

#include "renderer/data/ParticleSet.h"

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace glyphcast::data {

struct AtomColumns {
    std::size_t atoms = 0;
    const double* xyz = nullptr;           // atoms x 3, multiplied by `scale`
    double scale = 1.0;
    const long long* types = nullptr;      // 0-based, each in [0, 256) (checked by the caller); null: one type
    const long long* ids = nullptr;        // the atoms' keys; null: their places
    bool keepKeys = false;
    const float* values = nullptr;         // the colour column, named `valueName`; null: none
    std::string valueName;
};

// Positions relative to an origin (the first finite atom's rounded position when it is beyond
// 1e3 of (0, 0, 0)), atoms without a finite position skipped and counted, type ids, keys (none
// at all when an id is negative or past 32 bits), the colour column and its range. `types` of
// the set are left for the caller: typeCount() of them are used.
struct AssembledFrame {
    ParticleSet set;
    std::size_t typeCount = 1;  // the largest type id kept, plus one
};
AssembledFrame assembleFrame(const AtomColumns& c);

// Types named "type 1" .. "type n" (LAMMPS's numbering) or "<prefix> 0" .. with categorical
// colours and `radius`; then `radiusOverride` where given, unused types dropped, the set checked.
void finishTypedFrame(ParticleSet& set, std::size_t typeCount, bool oneBasedNames, const std::string& prefix, float radius,
                      const std::optional<float>& radiusOverride);

} // namespace glyphcast::data
