#pragma once

#include "renderer/data/ParticleSource.h"

#include <memory>
#include <string>

namespace glyphcast::data::lammps {

// LAMMPS text dumps ("dump atom" and "dump custom"): any column order; positions from x y z,
// xu yu zu (unwrapped), xs ys zs or xsu ysu zsu (scaled, orthogonal or triclinic box); types
// from "type" (1-based) or "element"; radius or diameter columns as per-particle radii; any
// other numeric column as a colour attribute. All timesteps are indexed when the file opens.
// Without a radius column, type radii default to 0.56 (V/N)^(1/3) of the first timestep's
// box: the touching radius of an fcc crystal of that density.
std::unique_ptr<ParticleSource> open(const std::string& path);

} // namespace glyphcast::data::lammps