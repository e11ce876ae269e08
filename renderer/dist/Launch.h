#pragma once

#include <cstdio>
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

// A tool built without MPI but started on several ranks: says so and gives the exit status (2);
// 0 where it may go on as one process.
inline int refuseRanksWithoutMpi(const char* tool) {
    const int ranks = launchedRanks();
    if (ranks <= 1) return 0;
    std::fprintf(stderr, "%s: started on %d ranks, but built without MPI (cmake -DGLYPHCAST_MPI=ON; deploy/install-deps.sh --profile mpi)\n", tool, ranks);
    return 2;
}

} // namespace glyphcast::dist
