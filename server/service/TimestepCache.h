#pragma once

// The timesteps a server holds, for every data set it serves: read, decoded and gridded by
// loader threads into a cache bounded by a memory budget, so the render thread only uploads
// and draws. The render thread says what it wants (want(): what viewers and stills show now,
// then what playing viewers will show next) and takes what is ready (acquire()); a timestep
// not ready yet is queued and the caller shows something else meanwhile. Data sets whose files
// can grow (a simulation still writing) are looked at every poll interval; new timesteps show
// in infos(), a file that lost what was read becomes the data set's error.
//
// Memory: an entry counts its host bytes (the particles, the grid) and, once uploaded, its GPU
// bytes (on llvmpipe both are this process's memory). Entries are evicted least recently used
// first, never one the last want() named, nor a scene somebody still holds (a viewer showing
// it). What viewers and stills show now loads even past the budget; prefetching stops at it.

#include "protocol/Messages.h"
#include "renderer/data/CellGrid.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/data/PreparedFrame.h"
#include "renderer/data/Quantize.h"
#include "renderer/gl/Residency.h"

#include <chrono>
#include <compare>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace glyphcast::gl {
class Scene;
class ScalarColumn;
}

namespace glyphcast::service {

struct DatasetSpec {
    std::string name;  // what clients call it
    std::string spec;  // a file, a file series (dump.*.lammpstrj) or synthetic:... (see glyphcast-render --help)
};

// What a frame shows: a data set's timestep with a colouring ("" = by type). The cache holds
// the timestep's scene (its particles, gridded) once, and each column it is coloured by apart
// (4 B a particle, in the scene's order), so a change of column loads only the column.
struct FrameKey {
    std::size_t dataset = 0;
    std::uint64_t timestep = 0;
    std::string colourBy;
    auto operator<=>(const FrameKey&) const = default;
};

struct TimestepCacheConfig {
    std::uint64_t budgetBytes = 0;  // 0: defaultBudget() of the machine and the first timesteps
    unsigned loaders = 2;           // loader threads (each load parses and grids on every core)
    unsigned buildThreads = 0;      // grid build threads a load uses (0: the machine's)
    int loaderNice = 10;            // the loader threads' nice value (0: as the render thread)
    // A trajectory's timestep gridded on the layout of one already held nearby (at most
    // kLayoutReach timesteps away) when it holds the same keys (data::FrameLayout); false:
    // every timestep sorted afresh.
    bool keepLayouts = true;
    data::GridSpec grid;
    data::PositionStorage positions = data::PositionStorage::Float;
    // Where scenes and columns are held: on the GPU (the GL path), or on the host with the CPU
    // renderer's tree, which a loader thread builds with the timestep (never the render thread).
    gl::Residency residency = gl::Residency::Gpu;
    std::chrono::milliseconds poll{1000};  // how often growing files are looked at; 0: never
    std::function<void(const std::string&)> log;  // load progress and errors, from any thread
    // A load ended or a data set changed: called on a loader or the poll thread, without the
    // cache's lock held; must not block (the render service wakes its thread).
    std::function<void()> changed;
    // Called on a loader thread as each load starts (tests hold loads back with it).
    std::function<void(const FrameKey&)> beforeLoad;
    // Wraps each data set's source as it is opened: on MPI ranks, one that keeps the rank's part
    // of every timestep (dist::RegionSource). A part's DatasetInfo names the whole set.
    std::function<std::unique_ptr<data::ParticleSource>(std::unique_ptr<data::ParticleSource>)> wrapSource;
};

// The default budget: a quarter of the machine's memory, and never less than every data set's
// first timestep plus three more of the largest (so playing one always has room to prefetch).
std::uint64_t defaultBudget(std::uint64_t machineBytes, const std::vector<std::uint64_t>& firstFrameBytes);
std::uint64_t machineMemoryBytes();

class TimestepCache {
public:
    // Opens every data set and loads its first timestep (the spec's frame=, else 0) on the
    // calling thread, which must be the render thread (scenes are uploaded). Throws
    // std::runtime_error naming the data set that failed.
    TimestepCache(const std::vector<DatasetSpec>& datasets, TimestepCacheConfig config);
    ~TimestepCache();  // stops the loader and poll threads; clear() first, on the render thread

    // ---- any thread ----
    // What clients are told of each data set, in the order given; `version` bumps whenever a
    // data set gained timesteps or broke.
    std::vector<protocol::DatasetInfo> infos() const;
    std::uint64_t infosVersion() const;
    // Looks at every data set that can grow now (what the poll thread does each interval, for
    // those it follows).
    void pollNow();

    struct Stats {
        std::uint64_t budgetBytes = 0, bytes = 0;  // held (and reserved for loads under way)
        std::size_t entries = 0, queued = 0, loading = 0;
        std::uint64_t loads = 0, failedLoads = 0, evictions = 0;
        std::uint64_t keptLayouts = 0;  // loads gridded on a nearby timestep's layout
        std::uint64_t hits = 0, misses = 0;  // acquire() found it ready / had to wait
        double lastLoadMs = 0, totalLoadMs = 0;
    };
    Stats stats() const;

    // ---- render thread ----
    enum class State { Ready, Loading, Failed };
    struct Lookup {
        State state = State::Loading;
        std::shared_ptr<gl::Scene> scene;  // Ready (and while only the column loads)
        std::shared_ptr<gl::ScalarColumn> column;  // Ready, with a colouring: the scene's column of that name
        std::string error;                 // Failed: why (a failed load is retried after kRetryAfter)
    };
    static constexpr std::chrono::seconds kRetryAfter{5};
    static constexpr std::uint64_t kLayoutReach = 4;
    // The scene of `key` and its column: Ready (what was prepared is uploaded now), Loading
    // (queued first if it was not: the scene, then the column), or Failed. A key the data set
    // does not hold fails.
    Lookup acquire(const FrameKey& key);
    // The columns of `scene` (a timestep of data set `dataset`) held on the GPU now: what a pick
    // reports of its particle.
    std::vector<std::shared_ptr<gl::ScalarColumn>> columnsOf(std::size_t dataset, std::uint64_t timestep, const gl::Scene& scene) const;
    // Whether acquire() would give a scene now (prepared or uploaded) or an error.
    bool settled(const FrameKey& key) const;
    // What is shown now (loaded in this order, past the budget if need be) and what comes next
    // (in order, while the budget allows). Queued loads named by neither are dropped.
    void want(const std::vector<FrameKey>& now, const std::vector<FrameKey>& next);
    std::uint64_t gpuBytes() const;
    void clear();  // every scene (before the GL context goes)

private:
    struct Dataset;
    struct Entry;
    struct PreparedColumn;
    using Clock = std::chrono::steady_clock;
    void loaderLoop();
    void pollLoop();
    void poll(Dataset& d);
    // Under mutex_: a load of `key` queued at `rank`; false when the budget has no room and
    // `force` is not set.
    bool ensure(const FrameKey& key, std::size_t rank, bool force, std::vector<std::shared_ptr<const void>>& victims);
    // Under mutex_: evicts until `extra` more bytes fit the budget; false when they cannot.
    bool makeRoom(std::uint64_t extra, std::vector<std::shared_ptr<const void>>& victims);
    bool holds(const FrameKey& key) const;  // under mutex_: the data set has that timestep and column
    // The render-thread halves of acquire(): the scene entry ({dataset, timestep, ""}) and a
    // column entry of that scene.
    Lookup acquireScene(const FrameKey& sceneKey);
    Lookup acquireColumn(const FrameKey& key, const std::shared_ptr<gl::Scene>& scene);
    // Under mutex_, for both: the entry of `key` when it is held (prepared or uploaded), after
    // counting the hit; else null, with `out` saying why (queued first if it was not there or
    // its failure is old enough to try again; Loading, or Failed).
    Entry* lookUp(const FrameKey& key, Lookup& out);
    // Under mutex_: the keys of the scene of `key`'s timestep, if it is held (prepared or uploaded).
    std::shared_ptr<const data::SceneKeys> heldKeys(const FrameKey& key) const;
    // Under mutex_: the layout of the held timestep of key's data set nearest to it (within
    // kLayoutReach; the same timestep in another colouring first), if any keeps keys.
    std::optional<data::FrameLayout> layoutNear(const FrameKey& key) const;
    std::uint64_t bytesHeld() const;        // under mutex_
    void log(const std::string& line) const;

    TimestepCacheConfig config_;
    std::vector<std::unique_ptr<Dataset>> datasets_;
    mutable std::mutex mutex_;
    std::condition_variable work_, pollWake_;
    std::map<FrameKey, Entry> entries_;
    std::set<FrameKey> wanted_;
    std::uint64_t useClock_ = 0, infosVersion_ = 0;
    std::uint64_t budget_ = 0;
    Stats stats_;
    bool stopping_ = false;
    std::vector<std::thread> loaders_;
    std::thread poller_;
};

} // namespace glyphcast::service
