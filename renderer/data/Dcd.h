#pragma once

#include "renderer/data/ParticleSource.h"

#include <memory>
#include <string>
#include <string_view>

namespace glyphcast::data::dcd {

// DCD trajectories (CHARMM, NAMD, LAMMPS `dump dcd`): Fortran unformatted records, either byte
// order, 4- or 8-byte record markers; CHARMM's unit cell and 4th dimension records are read
// past. A DCD holds positions only, so types come from a topology of the same atoms in file
// order (`traj.dcd?topology=sys.pdb`, any format openSource reads; a relative path is taken
// from the DCD's folder first): its first frame's types, radii and colours. Without one, every
// atom is one type with the 0.56 (V/N)^(1/3) touching radius of the first frame's cell or
// bounds. The frame count comes from the file's size (writers update the header's count late
// or never), so a DCD still being written is followed like a LAMMPS dump. Step labels are
// ISTART + i NSAVC where the header gives them. Fixed atoms (NAMNF > 0) are refused.
std::unique_ptr<ParticleSource> open(const std::string& path, const std::string& topology);

// The first record: 84 bytes that start with "CORD", in either byte order or marker size.
bool looksLike(std::string_view head);

} // namespace glyphcast::data::dcd
