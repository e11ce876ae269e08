#include "renderer/data/PreparedFrame.h"

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace glyphcast::data {

void checkSceneSize(ParticleSet& set) {
    if (set.isQuantized()) throw std::invalid_argument("a scene is made from float positions (it quantizes them itself)");
    set.dropNonFinite();
    if (set.positions.size() > kMaxSceneParticles)
        throw std::length_error("a scene holds at most " + std::to_string(kMaxSceneParticles) + " particles, this one has " + std::to_string(set.positions.size()));
}

std::uint32_t SceneKeys::find(std::uint32_t key) const {
    if (indexed()) return slot(key);
    const auto it = std::find(keyOf.begin(), keyOf.end(), key);
    return it == keyOf.end() ? kNoSlot : static_cast<std::uint32_t>(it - keyOf.begin());
}

std::shared_ptr<const SceneKeys> takeSceneKeys(ParticleSet& set, bool index) {
    if (set.keys.empty()) return nullptr;
    auto keys = std::make_shared<SceneKeys>();
    keys->keyOf = std::move(set.keys);
    keys->ids = set.keysAreIds;
    set.keys = {};
    std::uint32_t largest = 0;
    for (std::uint32_t k : keys->keyOf) largest = std::max(largest, k);
    if (!index || largest > 4 * static_cast<std::uint64_t>(keys->keyOf.size()) + 1024) return keys;
    keys->slotOf.assign(static_cast<std::size_t>(largest) + 1, SceneKeys::kNoSlot);
    for (std::size_t i = 0; i < keys->keyOf.size(); ++i) keys->slotOf[keys->keyOf[i]] = static_cast<std::uint32_t>(i);
    return keys;
}

namespace {

// Runs f(begin, end) over [0, n) in `threads` slices, one a thread.
template <class F>
void inSlices(std::size_t n, unsigned threads, F f) {
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back([&, t] { f(n * t / threads, n * (t + 1) / threads); });
    f(0, n / threads);
    for (std::thread& th : pool) th.join();
}

} // namespace

ParticleArray<std::uint32_t> rowsInOrder(const ParticleSet& set, const SceneKeys& keys, unsigned threads) {
    const std::size_t n = set.size();
    if (set.keys.size() != n || keys.keyOf.size() != n) return {};
    threads = std::clamp(threads ? threads : std::thread::hardware_concurrency(), 1u, 16u);
    std::size_t slots = keys.slotOf.size();
    if (!keys.indexed()) {
        std::uint32_t largest = 0;
        for (std::uint32_t k : keys.keyOf) largest = std::max(largest, k);
        if (largest > 4 * static_cast<std::uint64_t>(n) + 1024) {
            // Too sparse for an index by key: the set's (key, row) pairs sorted, searched.
            std::vector<std::pair<std::uint32_t, std::uint32_t>> byKey(n);
            for (std::size_t r = 0; r < n; ++r) byKey[r] = {set.keys[r], static_cast<std::uint32_t>(r)};
            std::sort(byKey.begin(), byKey.end());
            ParticleArray<std::uint32_t> order(n);
            for (std::size_t i = 0; i < n; ++i) {
                const auto it = std::lower_bound(byKey.begin(), byKey.end(), std::make_pair(keys.keyOf[i], 0u));
                if (it == byKey.end() || it->first != keys.keyOf[i]) return {};
                order[i] = it->second;
            }
            return order;
        }
        slots = static_cast<std::size_t>(largest) + 1;
    }
    ParticleArray<std::uint32_t> rowOf(slots, SceneKeys::kNoSlot), order(n);
    // Two rows of one key race to their slot (either wins): then some key of `keys` is in no
    // row, as there are as many rows as keys, and the gather below finds it missing.
    inSlices(n, threads, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i)
            if (const std::uint32_t k = set.keys[i]; k < rowOf.size()) std::atomic_ref<std::uint32_t>(rowOf[k]).store(static_cast<std::uint32_t>(i), std::memory_order_relaxed);
    });
    std::atomic<bool> complete{true};
    inSlices(n, threads, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i)
            if ((order[i] = rowOf[keys.keyOf[i]]) == SceneKeys::kNoSlot) {
                complete.store(false, std::memory_order_relaxed);
                return;
            }
    });
    if (!complete) return {};
    return order;
}

namespace {

template <class T>
void gather(ParticleArray<T>& column, const ParticleArray<std::uint32_t>& order, unsigned threads) {
    if (column.empty()) return;
    ParticleArray<T> out(column.size());
    inSlices(order.size(), threads, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) out[i] = column[order[i]];
    });
    column.swap(out);  // one column's copy at a time
}

} // namespace

PreparedFrame prepareFrame(ParticleSet set, glm::ivec3 gridResolution, PositionStorage positions, unsigned threads, const FrameLayout* like, bool indexKeys) {
    checkSceneSize(set);
    PreparedFrame frame;
    frame.set = std::move(set);
    frame.typicalRadius = frame.set.typicalRadius();
    GridBuildOptions options;
    options.threads = std::clamp(threads ? threads : std::thread::hardware_concurrency(), 1u, 16u);
    options.quantize = positions == PositionStorage::Quantized16 && frame.set.size() > 0;
    options.report = &frame.quantization;
    ParticleSet& s = frame.set;
    if (like && like->keys && like->keys->indexed() && like->grid.resolution == gridResolution && like->grid.reuses < kMaxLayoutReuses && s.size() > 0) {
        const ParticleArray<std::uint32_t> order = rowsInOrder(s, *like->keys, options.threads);
        if (!order.empty()) {
            gather(s.positions, order, options.threads);
            gather(s.typeIds, order, options.threads);
            gather(s.radii, order, options.threads);
            gather(s.colours, order, options.threads);
            if (s.attribute) gather(s.attribute->values, order, options.threads);
            s.keys = {};  // they are like->keys now
            const bool quantize = options.quantize;
            options.quantize = false;  // quantized only once the layout is known to be kept
            options.layout = &like->grid;
            frame.grid = CellGrid::build(s, gridResolution, options);
            if (frame.grid.looseness() <= kMaxLayoutLoosening * like->grid.sortedLooseness) {
                if (quantize) frame.quantization = quantizePositions(s, frame.grid);
                frame.keys = like->keys;
                return frame;
            }
            // Too loose: sorted afresh from this order, which holds like's keys.
            s.keys.assign(like->keys->keyOf.begin(), like->keys->keyOf.end());
            options.layout = nullptr;
            options.quantize = quantize;
        }
    }
    frame.grid = CellGrid::build(s, gridResolution, options);
    frame.keys = takeSceneKeys(s, indexKeys);
    return frame;
}

} // namespace glyphcast::data
