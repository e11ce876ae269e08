#pragma once

#include <string>
#include <vector>

namespace glyphcast::tools {

// glyphcast-bench accuracy (AccuracyBench.cpp): arguments after the subcommand; exit status.
int accuracy(const std::vector<std::string>& args);
// glyphcast-bench memory (MemoryBench.cpp): bytes per particle for every loader and option.
int memory(const std::vector<std::string>& args);
// glyphcast-bench trajectory (TrajectoryWriter.cpp): writes a synthetic trajectory to play.
int trajectory(const std::vector<std::string>& args);

} // namespace glyphcast::tools