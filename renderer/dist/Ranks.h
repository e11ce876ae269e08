#pragma once

// MPI for a distributed run (docs/DISTRIBUTED.md): the ranks, the partition's counts, the
// particles' exchange and the reductions that make every rank draw its part with the whole
// set's projection. Built with GLYPHCAST_MPI only.

#include "protocol/Box3.h"
#include "renderer/data/ParticleSet.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/dist/Partition.h"

#include <mpi.h>

#include <cstdint>
#include <string>

namespace glyphcast::dist {

// MPI for the life of the process: initialised on construction, finalised on destruction.
// MPI_THREAD_SERIALIZED: any one thread at a time calls MPI (the server's render thread).
class Ranks {
public:
    // `threads`: the MPI thread level wanted, MPI_THREAD_SERIALIZED at least (what is given may
    // be less than MPI_THREAD_MULTIPLE: threadLevel() says).
    Ranks(int& argc, char**& argv, int threads = MPI_THREAD_SERIALIZED);
    ~Ranks();
    Ranks(const Ranks&) = delete;
    Ranks& operator=(const Ranks&) = delete;

    int rank() const { return rank_; }
    int size() const { return size_; }
    MPI_Comm comm() const { return comm_; }
    // Every rank's local rank on its node: which GPU (EGL device) it takes.
    int localRank() const { return localRank_; }
    int threadLevel() const { return threadLevel_; }

private:
    MPI_Comm comm_ = MPI_COMM_NULL;
    int rank_ = 0, size_ = 1, localRank_ = 0, threadLevel_ = MPI_THREAD_SINGLE;
};

// Rank 0's text to every rank of `comm` (its length first): a collective.
void broadcastText(std::string& text, MPI_Comm comm);

// The partition's bin counts of every rank's particles (an all-reduce), for balancedPartition.
BinCounter binCounter(const data::ParticleSet& set, MPI_Comm comm);

// Moves every particle of `set` to the rank whose region of `partition` holds it: one
// all-to-all of the counts, then one for each per-particle array the set holds (every rank
// must hold the same arrays and the same type table). Particles arrive in rank order, each
// rank's in its order. Float positions only. Throws std::runtime_error where the ranks' sets
// differ in shape.
void exchangeParticles(data::ParticleSet& set, const Partition& partition, MPI_Comm comm);

// The whole set's bounds of particle centres (local frame) of every rank's share.
protocol::Box3 reduceCentreBounds(const data::ParticleSet& set, MPI_Comm comm);

// Timestep `frame` of `source` loaded by every rank of `comm` together (a collective): each
// rank reads its share of the rows where the format allows (dist/Shares.h: uncompressed LAMMPS
// dumps, MMPLD, series of them), and the shares are merged so that each holds its rows as one
// process reading the timestep whole would, with the whole timestep's facts (set.whole). Where
// the format does not allow it, every rank reads the timestep whole and keeps its share of the
// rows. Either way this rank's rows, not yet its region: exchangeParticles moves them there.
// `shared` (may be null) says which way it went; `allowShares` false reads whole timesteps
// always (for comparison). Throws data::DataError on every rank, with the message of the lowest
// rank that failed, when any rank's read fails.
data::ParticleSet loadShares(data::ParticleSource& source, std::size_t frame, const data::LoadOptions& options, MPI_Comm comm, bool* shared = nullptr,
                             bool allowShares = true);

} // namespace glyphcast::dist
