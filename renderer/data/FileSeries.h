#pragma once

#include "renderer/data/ParticleSource.h"

#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace glyphcast::data::series {

// A trajectory written a file a timestep, as LAMMPS writes a dump whose name holds "*"
// ("dump.*.lammpstrj": dump.0.lammpstrj, dump.100.lammpstrj, ...): one '*' in the file name
// (not in the folder) stands for the part that differs. Files are ordered by the number it
// stands for (by name where it is not a number); each may hold several frames. A file's step
// label is its own (a LAMMPS TIMESTEP), else that number.
//
// Files are opened when indexed and again for each load (none is held open: a series of 10^4
// files would hold 10^4 descriptors). refresh() adds files that appeared after the last one;
// the newest file not yet readable (still being written) waits for the next refresh.
bool isPattern(std::string_view location);

using OpenFile = std::function<std::unique_ptr<ParticleSource>(const std::string& path)>;
std::unique_ptr<ParticleSource> open(const std::string& pattern, OpenFile openFile);

} // namespace glyphcast::data::series
