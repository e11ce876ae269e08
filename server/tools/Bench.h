#pragma once

#include "protocol/Box3.h"
#include "renderer/data/ParticleSet.h"

#include <string>
#include <vector>

namespace glyphcast::tools {

// glyphcast-bench accuracy (AccuracyBench.cpp): arguments after the subcommand; exit status.
int accuracy(const std::vector<std::string>& args);
// glyphcast-bench memory (MemoryBench.cpp): bytes per particle for every loader and option.
int memory(const std::vector<std::string>& args);
// glyphcast-bench trajectory (TrajectoryWriter.cpp): writes a synthetic trajectory to play.
int trajectory(const std::vector<std::string>& args);
// Atom i of `s` at timestep t of that synthetic trajectory (`box`: s's centre bounds, inflated).
glm::vec3 trajectoryPosition(const data::ParticleSet& s, const protocol::Box3& box, std::size_t i, int t);
// glyphcast-bench timesteps (TimestepBench.cpp): a playing trajectory's frames with the
// culling carried across timesteps and started cold, in one run.
int timesteps(const std::vector<std::string>& args);
// glyphcast-bench interact (InteractBench.cpp): a pick and a highlight against a frame, through
// the render service.
int interact(const std::vector<std::string>& args);

} // namespace glyphcast::tools