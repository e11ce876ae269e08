#pragma once

#include "renderer/data/ParticleSource.h"

#include <memory>
#include <string>

namespace glyphcast::data::netcdf {

// AMBER NetCDF trajectories (convention 1.0: LAMMPS `dump netcdf`, OVITO, AMBER, MDAnalysis),
// classic, 64-bit offset, CDF-5 or netCDF-4, through libnetcdf (not thread-safe: every call
// holds one lock). `coordinates` [frame][atom][spatial] with its scale_factor; LAMMPS's
// per-atom `type` (or `atom_types`) gives the types, named "type k" as in its text dumps, and
// `id` the keys; any other numeric [frame][atom] or [atom] variable may colour. Time labels
// from `time`. Type radii default to the touching radius of the first frame's cell_lengths.
// A classic file being written is followed (its record count is read again); netCDF-4 is not.
std::unique_ptr<ParticleSource> open(const std::string& path);

} // namespace glyphcast::data::netcdf
