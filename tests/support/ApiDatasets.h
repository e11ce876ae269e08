#pragma once

// The data sets the HTTP API request parsers are tried against, in the unit test and in the
// fuzz target alike: "crack" (one timestep) and "run" (four, with a c_pe column). GL-free and
// gtest-free, so the fuzz target can include it.

#include "protocol/Messages.h"

#include <vector>

namespace glyphcast::test {

inline std::vector<protocol::DatasetInfo> apiDatasets() {
    protocol::DatasetInfo a;
    a.name = "crack";
    a.timesteps = 1;
    a.bounds = {{0, 0, 0}, {10, 10, 10}};
    protocol::DatasetInfo b = a;
    b.name = "run";
    b.timesteps = 4;
    b.colourBy = {"c_pe"};
    return {a, b};
}

} // namespace glyphcast::test
