#pragma once

#include "renderer/data/ParticleSource.h"

#include <memory>
#include <string>
#include <string_view>

namespace glyphcast::data {

// XYZ and extended XYZ (ASE/QUIP "Lattice=" and "Properties=" comment lines), many frames.
// Types by species name with van der Waals radii; Angstrom.
namespace xyz {
std::unique_ptr<ParticleSource> open(const std::string& path);
bool looksLike(std::string_view head);
} // namespace xyz

// GROMACS .gro: fixed columns, precision read from the decimal points; nm. Many frames.
namespace gro {
std::unique_ptr<ParticleSource> open(const std::string& path);
bool looksLike(std::string_view head);
} // namespace gro

// PDB: ATOM and HETATM records, MODEL/ENDMDL frames, element from columns 77-78 or the atom
// name; van der Waals radii; Angstrom.
namespace pdb {
std::unique_ptr<ParticleSource> open(const std::string& path);
bool looksLike(std::string_view head);
} // namespace pdb

} // namespace glyphcast::data