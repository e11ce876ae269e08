#pragma once

// Timesteps that the server's ranks load together (docs/DISTRIBUTED.md): each rank reads its
// share of the timestep's rows (dist::loadShares) and the particles then go to the ranks whose
// regions hold them (one all-to-all exchange), for every timestep loaded. A load is a collective,
// so rank 0 orders them: a load thread on every rank, over a communicator of its own (MPI
// threads: MULTIPLE, beside the render thread's frames), takes rank 0's orders one at a time.
//
// Rank 0's timestep cache asks its sources (ShareLoads::wrap) for a timestep: that becomes an
// order every rank carries out, and rank 0's cache gets rank 0's part. The other ranks keep
// their parts until their own caches ask for them, which they do when rank 0's frame names that
// timestep. A rank whose cache asks for a timestep it was not given (it dropped its part, or its
// cache evicted what rank 0's kept) asks rank 0 to order that load again.

#include "renderer/data/ParticleSource.h"
#include "renderer/dist/Partition.h"
#include "renderer/dist/Ranks.h"

#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <tuple>
#include <variant>
#include <vector>

namespace glyphcast::ranks {

class ShareLoads {
public:
    // On every rank, from the thread that started MPI, before any data set is opened. `log`
    // (may be empty) hears of a rank asking for a timestep again.
    explicit ShareLoads(dist::Ranks& ranks, std::function<void(const std::string&)> log = {});
    // Ends the load threads (rank 0 tells the others: call it there once rank 0's caches are gone).
    ~ShareLoads();
    ShareLoads(const ShareLoads&) = delete;
    ShareLoads& operator=(const ShareLoads&) = delete;

    // Rank 0: ends every rank's load thread. Later loads fail. Idempotent.
    void stop();

    // A data set's source as this rank's cache sees it: each timestep this rank's region of it.
    // Every rank wraps the same data sets in the same order (its TimestepCache opens them so).
    std::unique_ptr<data::ParticleSource> wrap(std::unique_ptr<data::ParticleSource> inner);

private:
    class Source;
    friend class Source;
    using Key = std::tuple<std::size_t, std::size_t, std::string>;  // data set, timestep, colour column
    using Part = std::variant<data::ParticleSet, data::DataError>;
    struct Request {
        std::size_t dataset = 0, frame = 0;
        data::LoadOptions options;
        bool remote = false;
        std::shared_ptr<std::optional<Part>> out;  // rank 0's own requests
    };

    data::ParticleSet load(std::size_t dataset, std::size_t frame, const data::LoadOptions& options);
    void rootLoop();
    void workerLoop();
    Part carryOut(std::size_t dataset, std::size_t frame, const data::LoadOptions& options);

    dist::Ranks& ranks_;
    std::function<void(const std::string&)> log_;
    MPI_Comm comm_ = MPI_COMM_NULL;
    std::vector<Source*> sources_;  // by data set, owned by the caches
    std::mutex sourceMutex_;        // a load's read, or a source's refresh: not both at once
    // Each data set's, from its first load; a deque, so that wrap() adding one leaves the one a
    // load is using where it is.
    std::deque<std::optional<dist::Partition>> partitions_;

    mutable std::mutex mutex_;
    std::condition_variable changed_;
    bool stopped_ = false;
    std::deque<Request> queue_;                      // rank 0: its own requests
    std::map<Key, std::pair<std::uint64_t, Part>> held_;  // other ranks: parts their caches have not taken
    std::optional<Key> loading_;                     // other ranks: the order being carried out
    std::uint64_t order_ = 0;                        // orders carried out
    std::thread thread_;
};

} // namespace glyphcast::ranks
