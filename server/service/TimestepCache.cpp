#include "server/service/TimestepCache.h"

#include "renderer/data/PreparedFrame.h"
#include "renderer/gl/ScalarColumn.h"
#include "renderer/gl/Scene.h"

#include <algorithm>
#include <cstdio>
#include <shared_mutex>
#include <stdexcept>
#include <sys/resource.h>
#include <unistd.h>

namespace glyphcast::service {

struct TimestepCache::Dataset {
    DatasetSpec spec;
    std::unique_ptr<data::ParticleSource> source;
    std::shared_mutex sourceLock;  // loads shared, refresh exclusive (ParticleSource's threads)
    data::LoadOptions options;     // from the spec's parameters
    // Its scenes index their keys (data::SceneKeys::slotOf, 4 B a particle) for carrying owners
    // and layouts between timesteps: a trajectory's, or a file that may grow into one.
    bool indexKeys = false;
    // Under mutex_:
    protocol::DatasetInfo info;
    std::uint64_t frameBytes = 0;  // the largest timestep's bytes: what a load is expected to take
};

enum class EntryState { Queued, Loading, Prepared, Uploaded, Failed };

// A column read for a scene, in its order, before its upload.
struct TimestepCache::PreparedColumn {
    std::string name;
    data::ParticleArray<float> values;
    float lo = 0, hi = 0;
    std::shared_ptr<const data::SceneKeys> order;  // the scene's keys: the order the values are in
};

// An entry is a scene (key.colourBy empty) or a column of one (key.colourBy its name).
struct TimestepCache::Entry {
    EntryState state = EntryState::Queued;
    std::unique_ptr<data::PreparedFrame> prepared;  // Prepared (null while it uploads)
    std::shared_ptr<const cpu::SphereTree> tree;    // Prepared, for a host scene: its tree
    std::shared_ptr<gl::Scene> scene;               // Uploaded
    std::unique_ptr<PreparedColumn> preparedColumn;  // a column's, Prepared
    std::shared_ptr<gl::ScalarColumn> column;        // a column's, Uploaded
    std::uint64_t bytes = 0;                        // held, or expected while it loads
    std::uint64_t lastUse = 0;
    std::size_t rank = 0;  // its place in what the render thread wants: lower loads first
    std::string error;     // Failed
    Clock::time_point failedAt;
    bool pinned() const { return (scene && scene.use_count() > 1) || (column && column.use_count() > 1); }
    bool held() const { return (state == EntryState::Prepared && (prepared || preparedColumn)) || (state == EntryState::Uploaded && (scene || column)); }
};

std::uint64_t machineMemoryBytes() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), pageSize = ::sysconf(_SC_PAGESIZE);
    return pages > 0 && pageSize > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(pageSize) : (8ull << 30);
}

std::uint64_t defaultBudget(std::uint64_t machineBytes, const std::vector<std::uint64_t>& firstFrameBytes) {
    std::uint64_t sum = 0, largest = 0;
    for (std::uint64_t b : firstFrameBytes) {
        sum += b;
        largest = std::max(largest, b);
    }
    return std::max(machineBytes / 4, sum + 3 * largest);
}

namespace {

// The step numbers and times of frames [from, frameCount()) appended to info's; a data set
// whose frames do not all have them has none.
void fillLabels(protocol::DatasetInfo& info, const data::ParticleSource& source, std::size_t from) {
    const std::size_t n = source.frameCount();
    for (std::size_t f = from; f < n; ++f) {
        const data::FrameLabel label = source.frameLabel(f);
        if (label.step && info.steps.size() == f) info.steps.push_back(*label.step);
        if (label.time && info.times.size() == f) info.times.push_back(*label.time);
    }
    if (info.steps.size() != n) info.steps.clear();
    if (info.times.size() != n) info.times.clear();
    info.timesteps = n;
}


FrameKey sceneOf(const FrameKey& key) { return FrameKey{key.dataset, key.timestep, {}}; }

// The colour column of `loaded` in the order of a scene of the same timestep: values[i] is the
// value of the particle with key order.keyOf[i]. Throws when the particles are not the scene's
// (the file changed since the scene was read).
data::ParticleArray<float> inSceneOrder(const data::ParticleSet& loaded, const data::SceneKeys& order, unsigned threads) {
    const data::ParticleArray<std::uint32_t> rows = data::rowsInOrder(loaded, order, threads);
    if (rows.empty()) throw std::runtime_error("the timestep's particles are not those of the timestep shown any more (the file changed)");
    const data::ParticleArray<float>& values = loaded.attribute->values;
    data::ParticleArray<float> out(rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) out[i] = values[rows[i]];
    return out;
}

} // namespace

TimestepCache::TimestepCache(const std::vector<DatasetSpec>& datasets, TimestepCacheConfig config) : config_(std::move(config)) {
    std::vector<std::uint64_t> firstBytes;
    for (std::size_t d = 0; d < datasets.size(); ++d) {
        const DatasetSpec& spec = datasets[d];
        auto dataset = std::make_unique<Dataset>();
        dataset->spec = spec;
        auto opened = data::openSource(spec.spec);
        if (auto* e = std::get_if<data::DataError>(&opened)) throw std::runtime_error("data set \"" + spec.name + "\": " + e->what());
        dataset->source = std::move(std::get<std::unique_ptr<data::ParticleSource>>(opened));
        if (config_.wrapSource) dataset->source = config_.wrapSource(std::move(dataset->source));
        std::size_t frame = 0;
        data::applySpecParams(data::parseDataSpec(spec.spec), dataset->options, frame);
        dataset->options.keepKeys = true;
        dataset->indexKeys = dataset->source->frameCount() > 1 || dataset->source->followable();
        const auto t0 = Clock::now();
        data::LoadOptions options = dataset->options;
        int lastPercent = -1;
        if (config_.log)
            options.progress = [&](std::uint64_t done, std::uint64_t total) {
                const int percent = static_cast<int>(100.0 * static_cast<double>(done) / static_cast<double>(std::max<std::uint64_t>(total, 1)));
                if (percent / 10 != lastPercent / 10) config_.log("loading " + spec.name + ": " + std::to_string(percent) + "%");
                lastPercent = percent;
            };
        auto loaded = data::loadFrame(*dataset->source, frame, options);
        if (auto* e = std::get_if<data::DataError>(&loaded)) throw std::runtime_error("data set \"" + spec.name + "\": " + e->what());
        data::ParticleSet set = std::move(std::get<data::ParticleSet>(loaded));
        if (set.size() == 0) throw std::runtime_error("data set \"" + spec.name + "\" holds no particles");
        data::keepPlacesAsKeys(set);
        protocol::DatasetInfo& info = dataset->info;
        info.name = spec.name;
        info.source = spec.spec;
        info.particles = set.whole ? set.whole->particles : set.size();
        info.bounds = set.whole ? set.whole->sphereBounds : set.sphereBounds();
        info.colourBy = dataset->source->attributeNames();
        for (const data::ParticleType& t : set.types) info.types.push_back({t.name, {t.colour.r, t.colour.g, t.colour.b}});
        info.following = config_.poll.count() > 0 && dataset->source->followable();
        fillLabels(info, *dataset->source, 0);
        // The first timestep grids while it uploads (Scene's own constructor), on this thread.
        const glm::ivec3 grid = config_.grid.resolve(set.centreBounds());
        auto scene = std::make_shared<gl::Scene>(std::move(set), grid, config_.positions, config_.buildThreads, dataset->indexKeys, config_.residency);
        // The spec's colour= column, read with the positions, becomes the timestep's first column.
        if (std::unique_ptr<gl::ScalarColumn> own = scene->releaseOwnColumn()) {
            Entry column;
            column.state = EntryState::Uploaded;
            column.bytes = own->gpuBytes() + own->hostBytes();
            column.column = std::shared_ptr<gl::ScalarColumn>(std::move(own));
            column.lastUse = ++useClock_;
            entries_.emplace(FrameKey{d, frame, dataset->options.colourBy}, std::move(column));
        }
        char line[256];
        std::snprintf(line, sizeof line, "loaded %s: %llu particles, %.1f MB on the host, %.1f MB on the GPU, in %.1f s%s", spec.name.c_str(),
                      static_cast<unsigned long long>(info.particles), static_cast<double>(scene->hostBytes()) / 1e6, static_cast<double>(scene->gpuBytes()) / 1e6,
                      std::chrono::duration<double>(Clock::now() - t0).count(), info.following ? " (following the file as it grows)" : "");
        log(line);
        Entry entry;
        entry.state = EntryState::Uploaded;
        entry.bytes = scene->hostBytes() + scene->gpuBytes();
        entry.scene = std::move(scene);
        entry.lastUse = ++useClock_;
        dataset->frameBytes = entry.bytes;
        firstBytes.push_back(entry.bytes);
        entries_.emplace(FrameKey{d, frame, {}}, std::move(entry));
        datasets_.push_back(std::move(dataset));
    }
    budget_ = config_.budgetBytes ? config_.budgetBytes : defaultBudget(machineMemoryBytes(), firstBytes);
    stats_.budgetBytes = budget_;
    for (unsigned i = 0; i < std::max(1u, config_.loaders); ++i) loaders_.emplace_back([this] { loaderLoop(); });
    const bool anyFollowed = std::any_of(datasets_.begin(), datasets_.end(), [](const auto& d) { return d->info.following; });
    if (anyFollowed) poller_ = std::thread([this] { pollLoop(); });
}

TimestepCache::~TimestepCache() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
    }
    work_.notify_all();
    pollWake_.notify_all();
    for (std::thread& t : loaders_) t.join();
    if (poller_.joinable()) poller_.join();
}

void TimestepCache::log(const std::string& line) const {
    if (config_.log) config_.log(line);
}

std::vector<protocol::DatasetInfo> TimestepCache::infos() const {
    std::lock_guard lock(mutex_);
    std::vector<protocol::DatasetInfo> out;
    for (const auto& d : datasets_) out.push_back(d->info);
    return out;
}

std::uint64_t TimestepCache::infosVersion() const {
    std::lock_guard lock(mutex_);
    return infosVersion_;
}

TimestepCache::Stats TimestepCache::stats() const {
    std::lock_guard lock(mutex_);
    Stats s = stats_;
    s.bytes = bytesHeld();
    s.entries = entries_.size();
    for (const auto& [key, e] : entries_) {
        s.queued += e.state == EntryState::Queued;
        s.loading += e.state == EntryState::Loading;
    }
    return s;
}

std::uint64_t TimestepCache::bytesHeld() const {
    std::uint64_t bytes = 0;
    for (const auto& [key, e] : entries_) bytes += e.bytes;
    return bytes;
}

std::optional<data::FrameLayout> TimestepCache::layoutNear(const FrameKey& key) const {
    const Entry* best = nullptr;
    std::uint64_t bestDistance = kLayoutReach + 1;
    for (auto it = entries_.lower_bound(FrameKey{key.dataset, key.timestep > kLayoutReach ? key.timestep - kLayoutReach : 0, {}});
         it != entries_.end() && it->first.dataset == key.dataset && it->first.timestep <= key.timestep + kLayoutReach; ++it) {
        const Entry& e = it->second;
        const bool held = (e.state == EntryState::Prepared && e.prepared) || (e.state == EntryState::Uploaded && e.scene);
        const std::uint64_t distance = it->first.timestep > key.timestep ? it->first.timestep - key.timestep : key.timestep - it->first.timestep;
        if (held && distance < bestDistance) {  // key's own entry is loading; another colouring of its timestep is the best
            best = &e;
            bestDistance = distance;
        }
    }
    if (!best) return std::nullopt;
    // Immutable once made (a Scene's grid and keys never change), so copied from any thread.
    const data::CellGrid& grid = best->scene ? best->scene->grid() : best->prepared->grid;
    const std::shared_ptr<const data::SceneKeys>& keys = best->scene ? best->scene->keys() : best->prepared->keys;
    if (!keys || !keys->indexed()) return std::nullopt;
    return data::FrameLayout{keys, grid.layout()};
}

bool TimestepCache::holds(const FrameKey& key) const {
    if (key.dataset >= datasets_.size()) return false;
    const protocol::DatasetInfo& info = datasets_[key.dataset]->info;
    return key.timestep < info.timesteps && !protocol::colourByError(info, key.colourBy);
}

// ---- loads ----

std::shared_ptr<const data::SceneKeys> TimestepCache::heldKeys(const FrameKey& key) const {
    const auto it = entries_.find(sceneOf(key));
    if (it == entries_.end()) return nullptr;
    const Entry& e = it->second;
    if (e.state == EntryState::Prepared && e.prepared) return e.prepared->keys;
    if (e.state == EntryState::Uploaded && e.scene) return e.scene->keys();
    return nullptr;
}

void TimestepCache::loaderLoop() {
    // Below the render thread: where they share cores (llvmpipe renders on the CPU) frames come
    // first and loads take what is left; the threads a load starts (parsing, the grid) inherit it.
    if (config_.loaderNice) ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), config_.loaderNice);
    for (;;) {
        std::unique_lock lock(mutex_);
        std::map<FrameKey, Entry>::iterator next;
        // A column waits for its scene (it is gathered into the scene's order by key).
        auto ready = [&](const std::map<FrameKey, Entry>::iterator& it) {
            return it->second.state == EntryState::Queued && (it->first.colourBy.empty() || heldKeys(it->first));
        };
        work_.wait(lock, [&] {
            if (stopping_) return true;
            next = entries_.end();
            for (auto it = entries_.begin(); it != entries_.end(); ++it)
                if (ready(it) && (next == entries_.end() || it->second.rank < next->second.rank)) next = it;
            return next != entries_.end();
        });
        if (stopping_) return;
        const FrameKey key = next->first;
        next->second.state = EntryState::Loading;
        Dataset& d = *datasets_[key.dataset];
        data::LoadOptions options = d.options;
        options.colourBy = key.colourBy;
        const bool column = !key.colourBy.empty();
        std::shared_ptr<const data::SceneKeys> order = column ? heldKeys(key) : nullptr;
        // A scene read while one of its columns is wanted reads that column too (one parse).
        std::optional<FrameKey> alongside;
        if (!column)
            for (auto it = entries_.upper_bound(key); it != entries_.end() && it->first.dataset == key.dataset && it->first.timestep == key.timestep; ++it)
                if (it->second.state == EntryState::Queued) {
                    alongside = it->first;
                    it->second.state = EntryState::Loading;
                    options.colourBy = it->first.colourBy;
                    break;
                }
        const std::optional<data::FrameLayout> layout = !column && config_.keepLayouts && d.indexKeys ? layoutNear(key) : std::nullopt;
        lock.unlock();

        if (config_.beforeLoad) config_.beforeLoad(key);
        const auto t0 = Clock::now();
        std::unique_ptr<data::PreparedFrame> prepared;
        std::shared_ptr<const cpu::SphereTree> tree;
        std::unique_ptr<PreparedColumn> preparedColumn;
        std::string error;
        try {
            data::ParticleSet set;
            {
                std::shared_lock source(d.sourceLock);
                auto loaded = data::loadFrame(*d.source, static_cast<std::size_t>(key.timestep), options);
                if (auto* e = std::get_if<data::DataError>(&loaded)) throw std::runtime_error(e->what());
                set = std::move(std::get<data::ParticleSet>(loaded));
            }
            data::keepPlacesAsKeys(set);
            if (column) {
                if (!set.attribute) throw std::runtime_error("timestep " + std::to_string(key.timestep) + " has no column \"" + key.colourBy + "\"");
                preparedColumn = std::make_unique<PreparedColumn>();
                preparedColumn->values = inSceneOrder(set, *order, config_.buildThreads);
            } else {
                const glm::ivec3 grid = config_.grid.resolve(set.centreBounds());
                prepared = std::make_unique<data::PreparedFrame>(
                    data::prepareFrame(std::move(set), grid, config_.positions, config_.buildThreads, layout ? &*layout : nullptr, d.indexKeys));
                if (alongside && prepared->set.attribute) {  // sorted with the particles: already in the scene's order
                    preparedColumn = std::make_unique<PreparedColumn>();
                    preparedColumn->values = std::move(prepared->set.attribute->values);
                    preparedColumn->lo = prepared->set.attribute->min;
                    preparedColumn->hi = prepared->set.attribute->max;
                    preparedColumn->order = prepared->keys;
                }
                if (prepared->set.attribute) prepared->set.attribute.reset();
                if (config_.residency == gl::Residency::Host)
                    tree = std::make_shared<const cpu::SphereTree>(cpu::SphereTree::build(prepared->set, prepared->grid, config_.buildThreads));
            }
            if (column) {
                const data::ParticleAttribute& a = *set.attribute;
                preparedColumn->lo = a.min;
                preparedColumn->hi = a.max;
                preparedColumn->order = order;
            }
            if (preparedColumn) preparedColumn->name = column ? key.colourBy : alongside->colourBy;
        } catch (const std::bad_alloc&) {
            error = "out of memory loading timestep " + std::to_string(key.timestep);
        } catch (const std::exception& e) {
            error = e.what();
        }
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

        lock.lock();
        auto fail = [&](Entry& e) {
            e.state = EntryState::Failed;
            e.error = error;
            e.failedAt = Clock::now();
            e.bytes = 0;
            ++stats_.failedLoads;
        };
        auto prepare = [&](Entry& e, std::unique_ptr<PreparedColumn> c) {
            e.state = EntryState::Prepared;
            e.bytes = c->values.size() * sizeof(float);
            e.preparedColumn = std::move(c);
        };
        Entry& e = entries_.at(key);  // Loading entries are never erased
        if (prepared) {
            e.state = EntryState::Prepared;
            if (prepared->grid.reuses() > 0) ++stats_.keptLayouts;
            // Counted as it will be once uploaded (the largest timestep's bytes, GPU included), so
            // a budget of k timesteps holds k of them whether uploaded or not.
            e.bytes = std::max<std::uint64_t>(prepared->hostBytes() + (tree ? tree->bytes() : 0), d.frameBytes);
            e.prepared = std::move(prepared);
            e.tree = std::move(tree);
            ++stats_.loads;
            stats_.lastLoadMs = ms;
            stats_.totalLoadMs += ms;
        } else if (column && preparedColumn) {
            prepare(e, std::move(preparedColumn));
            ++stats_.loads;
        } else {
            fail(e);
        }
        if (alongside) {
            Entry& c = entries_.at(*alongside);
            if (preparedColumn) prepare(c, std::move(preparedColumn));
            else if (!error.empty()) fail(c);
            else c.state = EntryState::Queued;  // the set had no such column: a load of its own says why
        }
        lock.unlock();
        if (!error.empty()) log("data set \"" + d.spec.name + "\" timestep " + std::to_string(key.timestep) + (column ? " column " + key.colourBy : "") + ": " + error);
        if (config_.changed) config_.changed();
    }
}

bool TimestepCache::makeRoom(std::uint64_t extra, std::vector<std::shared_ptr<const void>>& victims) {
    std::uint64_t held = bytesHeld();
    while (held + extra > budget_) {
        auto victim = entries_.end();
        for (auto it = entries_.begin(); it != entries_.end(); ++it) {
            const Entry& e = it->second;
            const bool done = e.state == EntryState::Failed || e.held();
            if (!done || e.pinned() || wanted_.count(it->first)) continue;
            if (victim == entries_.end() || e.lastUse < victim->second.lastUse) victim = it;
        }
        if (victim == entries_.end()) return false;
        held -= victim->second.bytes;
        // Freed outside the lock (munmap of a large set takes a while), on this (render) thread.
        if (victim->second.scene) victims.push_back(std::move(victim->second.scene));
        if (victim->second.prepared) victims.push_back(std::shared_ptr<data::PreparedFrame>(std::move(victim->second.prepared)));
        if (victim->second.tree) victims.push_back(std::move(victim->second.tree));
        if (victim->second.column) victims.push_back(std::move(victim->second.column));
        if (victim->second.preparedColumn) victims.push_back(std::shared_ptr<PreparedColumn>(std::move(victim->second.preparedColumn)));
        entries_.erase(victim);
        ++stats_.evictions;
    }
    return true;
}

bool TimestepCache::ensure(const FrameKey& key, std::size_t rank, bool force, std::vector<std::shared_ptr<const void>>& victims) {
    if (!holds(key)) return true;  // acquire() says why; nothing to load
    if (auto it = entries_.find(key); it != entries_.end()) {
        it->second.rank = rank;
        if (force) it->second.lastUse = ++useClock_;
        return true;
    }
    const std::uint64_t expected = key.colourBy.empty() ? datasets_[key.dataset]->frameBytes : datasets_[key.dataset]->info.particles * sizeof(float);
    if (!makeRoom(expected, victims) && !force) return false;
    Entry e;
    e.bytes = expected;
    e.rank = rank;
    e.lastUse = ++useClock_;
    entries_.emplace(key, std::move(e));
    work_.notify_one();
    return true;
}

void TimestepCache::want(const std::vector<FrameKey>& nowShown, const std::vector<FrameKey>& nextShown) {
    // Each frame key is its timestep's scene, then (coloured) the column.
    auto entriesOf = [](const std::vector<FrameKey>& keys) {
        std::vector<FrameKey> out;
        for (const FrameKey& k : keys) {
            out.push_back(sceneOf(k));
            if (!k.colourBy.empty()) out.push_back(k);
        }
        return out;
    };
    const std::vector<FrameKey> now = entriesOf(nowShown), next = entriesOf(nextShown);
    std::vector<std::shared_ptr<const void>> victims;
    {
        std::lock_guard lock(mutex_);
        wanted_.clear();
        wanted_.insert(now.begin(), now.end());
        wanted_.insert(next.begin(), next.end());
        // Queued loads nobody wants any more are dropped (a viewer stopped playing).
        for (auto it = entries_.begin(); it != entries_.end();) {
            if (it->second.state == EntryState::Queued && !wanted_.count(it->first)) it = entries_.erase(it);
            else ++it;
        }
        std::size_t rank = 1;  // 0: what acquire() asked for
        for (const FrameKey& k : now) ensure(k, rank++, true, victims);
        for (const FrameKey& k : next)
            if (!ensure(k, rank++, false, victims)) break;
    }
    victims.clear();
}

TimestepCache::Lookup TimestepCache::acquire(const FrameKey& key) {
    {
        std::lock_guard lock(mutex_);
        if (!holds(key)) {
            Lookup out;
            out.state = State::Failed;
            if (key.dataset >= datasets_.size()) out.error = "no such data set";
            else if (auto e = protocol::timestepError(datasets_[key.dataset]->info, key.timestep)) out.error = *e;
            else out.error = protocol::colourByError(datasets_[key.dataset]->info, key.colourBy).value_or("cannot be shown");
            return out;
        }
    }
    Lookup scene = acquireScene(sceneOf(key));
    if (scene.state != State::Ready || key.colourBy.empty()) return scene;
    return acquireColumn(key, scene.scene);
}

TimestepCache::Entry* TimestepCache::lookUp(const FrameKey& key, Lookup& out) {
    auto it = entries_.find(key);
    if (it == entries_.end()) {
        std::vector<std::shared_ptr<const void>> victims;  // none: forced loads evict nothing they could not
        ensure(key, 0, true, victims);
        entries_.at(key).rank = 0;
        ++stats_.misses;
        return nullptr;
    }
    Entry& e = it->second;
    e.lastUse = ++useClock_;
    switch (e.state) {
    case EntryState::Queued:
    case EntryState::Loading:
        e.rank = 0;
        ++stats_.misses;
        work_.notify_one();
        return nullptr;
    case EntryState::Failed:
        if (Clock::now() - e.failedAt < kRetryAfter) {
            out.state = State::Failed;
            out.error = e.error;
            return nullptr;
        }
        e.state = EntryState::Queued;
        e.rank = 0;
        e.bytes = key.colourBy.empty() ? datasets_[key.dataset]->frameBytes : datasets_[key.dataset]->info.particles * sizeof(float);
        work_.notify_one();
        return nullptr;
    case EntryState::Uploaded:
    case EntryState::Prepared:
        ++stats_.hits;
        return &e;
    }
    return nullptr;
}

TimestepCache::Lookup TimestepCache::acquireScene(const FrameKey& key) {
    Lookup out;
    std::unique_ptr<data::PreparedFrame> prepared;
    std::shared_ptr<const cpu::SphereTree> tree;
    {
        std::lock_guard lock(mutex_);
        Entry* e = lookUp(key, out);
        if (!e) return out;
        if (e->state == EntryState::Uploaded) {
            out.state = State::Ready;
            out.scene = e->scene;
            return out;
        }
        prepared = std::move(e->prepared);
        tree = std::move(e->tree);
    }
    // The upload, outside the lock (the loaders go on meanwhile); a host scene takes its tree.
    std::shared_ptr<gl::Scene> scene;
    std::string error;
    try {
        scene = std::make_shared<gl::Scene>(std::move(*prepared), config_.residency, std::move(tree));
    } catch (const std::exception& ex) {
        error = std::string("upload failed: ") + ex.what();
    }
    std::lock_guard lock(mutex_);
    Entry& e = entries_.at(key);  // a Prepared entry without its frame is never evicted
    if (scene) {
        e.state = EntryState::Uploaded;
        e.bytes = scene->hostBytes() + scene->gpuBytes();
        e.scene = scene;
        datasets_[key.dataset]->frameBytes = std::max(datasets_[key.dataset]->frameBytes, e.bytes);
        out.state = State::Ready;
        out.scene = std::move(scene);
    } else {
        e.state = EntryState::Failed;
        e.error = error;
        e.failedAt = Clock::now();
        e.bytes = 0;
        out.state = State::Failed;
        out.error = error;
    }
    // Columns read for this timestep's scene before it was read again (an eviction between) are
    // in another order: read them again.
    if (out.scene)
        for (auto it = entries_.upper_bound(key); it != entries_.end() && it->first.dataset == key.dataset && it->first.timestep == key.timestep; ++it) {
            Entry& c = it->second;
            const bool stale = (c.column && c.column->order() != out.scene->keys()) || (c.preparedColumn && c.preparedColumn->order != out.scene->keys());
            if (c.held() && stale && !c.pinned()) {
                c.column.reset();
                c.preparedColumn.reset();
                c.state = EntryState::Queued;
                work_.notify_one();
            }
        }
    return out;
}

TimestepCache::Lookup TimestepCache::acquireColumn(const FrameKey& key, const std::shared_ptr<gl::Scene>& scene) {
    Lookup out;
    out.scene = scene;  // what the caller may show while the column loads
    std::unique_ptr<PreparedColumn> prepared;
    {
        std::lock_guard lock(mutex_);
        if (auto it = entries_.find(key); it != entries_.end()) {
            Entry& e = it->second;
            const bool stale = (e.column && e.column->order() != scene->keys()) || (e.preparedColumn && e.preparedColumn->order != scene->keys());
            if (e.held() && stale) {  // gathered for an earlier read of the timestep
                if (e.pinned()) return out;  // a viewer still shows it with that scene: read again once it lets go
                e.column.reset();
                e.preparedColumn.reset();
                e.state = EntryState::Queued;
            }
        }
        Entry* e = lookUp(key, out);
        if (!e) return out;
        if (e->state == EntryState::Uploaded) {
            out.state = State::Ready;
            out.column = e->column;
            return out;
        }
        prepared = std::move(e->preparedColumn);
    }
    std::shared_ptr<gl::ScalarColumn> column;
    std::string error;
    try {
        column = std::make_shared<gl::ScalarColumn>(prepared->name, prepared->values, prepared->lo, prepared->hi, prepared->order, config_.residency);
    } catch (const std::exception& ex) {
        error = std::string("upload failed: ") + ex.what();
    }
    std::lock_guard lock(mutex_);
    Entry& e = entries_.at(key);
    if (column) {
        e.state = EntryState::Uploaded;
        e.bytes = column->gpuBytes() + column->hostBytes();
        e.column = column;
        out.state = State::Ready;
        out.column = std::move(column);
    } else {
        e.state = EntryState::Failed;
        e.error = error;
        e.failedAt = Clock::now();
        e.bytes = 0;
        out.state = State::Failed;
        out.error = error;
    }
    return out;
}

std::vector<std::shared_ptr<gl::ScalarColumn>> TimestepCache::columnsOf(std::size_t dataset, std::uint64_t timestep, const gl::Scene& scene) const {
    std::lock_guard lock(mutex_);
    std::vector<std::shared_ptr<gl::ScalarColumn>> out;
    const FrameKey key{dataset, timestep, {}};
    for (auto it = entries_.upper_bound(key); it != entries_.end() && it->first.dataset == dataset && it->first.timestep == timestep; ++it)
        if (it->second.state == EntryState::Uploaded && it->second.column && it->second.column->order() == scene.keys()) out.push_back(it->second.column);
    return out;
}

bool TimestepCache::settled(const FrameKey& key) const {
    std::lock_guard lock(mutex_);
    if (!holds(key)) return true;
    auto settledEntry = [&](const FrameKey& k) {
        const auto it = entries_.find(k);
        if (it == entries_.end()) return false;
        const Entry& e = it->second;
        return e.held() || (e.state == EntryState::Failed && Clock::now() - e.failedAt < kRetryAfter);
    };
    return settledEntry(sceneOf(key)) && (key.colourBy.empty() || settledEntry(key));
}

std::uint64_t TimestepCache::gpuBytes() const {
    std::lock_guard lock(mutex_);
    std::uint64_t bytes = 0;
    for (const auto& [key, e] : entries_) {
        if (e.scene) bytes += e.scene->gpuBytes();
        if (e.column) bytes += e.column->gpuBytes();
    }
    return bytes;
}

void TimestepCache::clear() {
    std::map<FrameKey, Entry> gone;
    {
        std::lock_guard lock(mutex_);
        // Loads under way finish into entries that must stay; everything else goes.
        for (auto it = entries_.begin(); it != entries_.end();) {
            if (it->second.state == EntryState::Loading) {
                ++it;
                continue;
            }
            auto node = entries_.extract(it++);
            gone.insert(std::move(node));
        }
    }
}

// ---- growing files ----

void TimestepCache::pollLoop() {
    std::unique_lock lock(mutex_);
    while (!stopping_) {
        pollWake_.wait_for(lock, config_.poll, [&] { return stopping_; });
        if (stopping_) return;
        lock.unlock();
        pollNow();
        lock.lock();
    }
}

void TimestepCache::pollNow() {
    for (std::size_t i = 0; i < datasets_.size(); ++i)
        if (datasets_[i]->source->followable()) poll(*datasets_[i]);
}

void TimestepCache::poll(Dataset& d) {
    std::size_t added = 0;
    std::string error;
    protocol::DatasetInfo grown;
    {
        std::unique_lock source(d.sourceLock);  // waits for loads of this data set under way
        try {
            added = d.source->refresh();
        } catch (const std::exception& e) {
            error = e.what();
        }
        if (added) {
            std::lock_guard lock(mutex_);
            grown = d.info;
        }
        if (added) fillLabels(grown, *d.source, static_cast<std::size_t>(grown.timesteps));
    }
    bool changed = false;
    {
        std::lock_guard lock(mutex_);
        if (added) {
            d.info.timesteps = grown.timesteps;
            d.info.steps = std::move(grown.steps);
            d.info.times = std::move(grown.times);
            changed = true;
        }
        if (error != d.info.error) {
            d.info.error = error;
            changed = true;
        }
        if (changed) ++infosVersion_;
    }
    if (added) log("data set \"" + d.spec.name + "\": " + std::to_string(added) + " new timestep" + (added == 1 ? "" : "s") + ", " + std::to_string(grown.timesteps) + " in all");
    if (!error.empty() && changed) log("data set \"" + d.spec.name + "\": " + error);
    if (changed && config_.changed) config_.changed();
}

} // namespace glyphcast::service
