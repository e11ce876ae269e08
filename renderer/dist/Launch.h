#pragma once

#include <cstdlib>
#include <string>

namespace glyphcast::dist {

// The ranks a launcher (mpirun, mpiexec, srun) started this process among, from the environment
// it sets (Open MPI, MPICH/PMI, PMIx, Slurm), without starting MPI: 1 when started alone.
inline int launchedRanks() {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"}) {
        if (const char* v = std::getenv(name); v && *v) {
            const int n = std::atoi(v);
            if (n > 0) return n;
        }
    }
    return 1;
}

// Whether a launcher started this process (even as a single rank).
inline bool launchedByMpi() {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
        if (const char* v = std::getenv(name); v && *v) return true;
    return false;
}

} // namespace glyphcast::dist
