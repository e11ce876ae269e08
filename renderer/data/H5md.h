#pragma once

#include "renderer/data/ParticleSource.h"

#include <memory>
#include <string>
#include <string_view>

namespace glyphcast::data::h5md {

// H5MD 1.0/1.1 trajectories (LAMMPS `dump h5md`, pyh5md, h5py following the specification),
// through libhdf5: the first group under /particles with a `position` element (or the one
// `?group=` names). Position time series [frames][N][3] (a fixed-in-time [N][3] is one frame);
// `species` (fixed [N] or a time series) gives the types, LAMMPS-style 1-based values named
// "type k"; `id` gives the keys across frames; every other scalar element ([N] fixed or
// [frames][N]) may colour. Step and time labels from position's `step` and `time`, explicit or
// fixed-interval (`offset` attribute). Type radii default to the touching radius of the first
// box's edges. Not followed while written: HDF5 files are readable only once closed, unless
// written in SWMR mode.
std::unique_ptr<ParticleSource> open(const std::string& path, const std::string& group);

// What the HDF5 file at `path` is: H5MD has an /h5md group (netCDF-4 files are HDF5 too).
enum class Hdf5Kind { Unreadable, H5md, Other };
Hdf5Kind probe(const std::string& path);

} // namespace glyphcast::data::h5md
