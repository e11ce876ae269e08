#include "renderer/data/CellGrid.h"

#include "renderer/data/Quantize.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <limits>
#include <mutex>
#include <thread>
#include <utility>

#include <sys/mman.h>
#include <unistd.h>

namespace glyphcast::data {
namespace {

// Morton code bits per axis inside a cell: 64 steps per axis is finer than the particle
// spacing of any cell the grid is meant for (thousands of particles), and keeps the key at
// cell bits + 18, three radix passes for the default 15^3 grid.
constexpr int kMortonBits = 6;

// Spreads the low 10 bits of v so there are two zero bits between each (for 3D Morton codes).
std::uint32_t spread10(std::uint32_t v) {
    v &= 0x3ff;
    v = (v | (v << 16)) & 0x030000ff;
    v = (v | (v << 8)) & 0x0300f00f;
    v = (v | (v << 4)) & 0x030c30c3;
    v = (v | (v << 2)) & 0x09249249;
    return v;
}

// The per-particle arrays of a set, moved together by every sort below.
struct Columns {
    glm::vec3* pos = nullptr;
    std::uint8_t* type = nullptr;
    float* radius = nullptr;
    glm::u8vec4* colour = nullptr;
    float* scalar = nullptr;
    std::uint32_t* key = nullptr;

    explicit Columns(ParticleSet& s)
        : pos(s.positions.data()), type(s.typeIds.empty() ? nullptr : s.typeIds.data()), radius(s.radii.empty() ? nullptr : s.radii.data()),
          colour(s.colours.empty() ? nullptr : s.colours.data()), scalar(s.attribute && !s.attribute->values.empty() ? s.attribute->values.data() : nullptr),
          key(s.keys.empty() ? nullptr : s.keys.data()) {}

    void swap(std::size_t i, std::size_t j) const {
        std::swap(pos[i], pos[j]);
        if (type) std::swap(type[i], type[j]);
        if (radius) std::swap(radius[i], radius[j]);
        if (colour) std::swap(colour[i], colour[j]);
        if (scalar) std::swap(scalar[i], scalar[j]);
        if (key) std::swap(key[i], key[j]);
    }
    void rotate(std::size_t first, std::size_t middle, std::size_t last) const {
        std::rotate(pos + first, pos + middle, pos + last);
        if (type) std::rotate(type + first, type + middle, type + last);
        if (radius) std::rotate(radius + first, radius + middle, radius + last);
        if (colour) std::rotate(colour + first, colour + middle, colour + last);
        if (scalar) std::rotate(scalar + first, scalar + middle, scalar + last);
        if (key) std::rotate(key + first, key + middle, key + last);
    }
};

// Where a centre falls: its cell, and its Morton code inside the cell (kMortonBits a axis).
struct Binning {
    glm::vec3 origin{0.0f}, toCell{1.0f}, isotropic{1.0f};
    glm::ivec3 res{1};

    glm::vec3 scaled(const glm::vec3& p) const { return glm::clamp((p - origin) * toCell, glm::vec3(0.0f), glm::vec3(res) - 1e-3f); }
    static glm::vec3 cellCorner(const glm::vec3& c, const glm::ivec3& res) { return glm::min(glm::floor(c), glm::vec3(res - 1)); }
    std::uint32_t cellOf(const glm::vec3& p) const {
        const glm::vec3 cell = cellCorner(scaled(p), res);
        return (static_cast<std::uint32_t>(cell.z) * static_cast<std::uint32_t>(res.y) + static_cast<std::uint32_t>(cell.y)) * static_cast<std::uint32_t>(res.x) +
               static_cast<std::uint32_t>(cell.x);
    }
    std::uint32_t mortonOf(const glm::vec3& p) const {
        const glm::vec3 c = scaled(p);
        const glm::vec3 frac = (c - cellCorner(c, res)) * isotropic * static_cast<float>((1 << kMortonBits) - 1);
        return spread10(static_cast<std::uint32_t>(frac.x)) | (spread10(static_cast<std::uint32_t>(frac.y)) << 1) | (spread10(static_cast<std::uint32_t>(frac.z)) << 2);
    }
};

// American flag sort of [first, last) into buckets 0..counts.size()-1 by bucketOf(i) (of the
// element now at i), in place with swap(i, j): each element is read, then swapped straight into
// its bucket. `counts` holds how many of each there are; returns where each bucket starts (and,
// last, where they end).
template <class BucketOf, class Swap>
std::vector<std::size_t> flagSort(std::size_t first, const std::vector<std::size_t>& counts, BucketOf bucketOf, Swap swap) {
    std::vector<std::size_t> starts(counts.size() + 1, first);
    for (std::size_t b = 0; b < counts.size(); ++b) starts[b + 1] = starts[b] + counts[b];
    std::vector<std::size_t> next(starts.begin(), starts.end() - 1);
    for (std::size_t b = 0; b < counts.size(); ++b) {
        const std::size_t end = starts[b + 1];
        while (next[b] < end) {
            const std::size_t d = bucketOf(next[b]);
            if (d == b) ++next[b];
            else swap(next[b], next[d]++);
        }
    }
    return starts;
}

bool lessByPosition(const glm::vec3& a, const glm::vec3& b) {
    if (a.x != b.x) return a.x < b.x;
    if (a.y != b.y) return a.y < b.y;
    return a.z < b.z;
}

// Morton order of one cell: its codes computed once into `keys` (a thread's, reused), then an
// in-place MSD radix sort, 3 bits (one octree level) at a time from the top, moving the codes
// with the particles; runs of equal codes by position, so the order does not depend on the order
// before (and so not on the thread count). Up to kMaxTieRun of them: a longer run (many
// particles in one 1/64 of a cell) keeps its order.
constexpr std::size_t kMaxTieRun = 32;
struct MortonSort {
    const Columns& c;
    std::uint32_t* keys;  // keys[i - base] is particle i's code
    std::size_t base;

    void swap(std::size_t i, std::size_t j) const {
        c.swap(i, j);
        std::swap(keys[i - base], keys[j - base]);
    }
    void run(std::size_t first, std::size_t last, int level) const {
        if (last - first < 2) return;
        if (level == kMortonBits) {
            if (last - first > kMaxTieRun) return;
            for (std::size_t i = first + 1; i < last; ++i)
                for (std::size_t j = i; j > first && lessByPosition(c.pos[j], c.pos[j - 1]); --j) swap(j, j - 1);
            return;
        }
        const int shift = 3 * (kMortonBits - 1 - level);
        auto digit = [&](std::size_t i) { return static_cast<std::size_t>((keys[i - base] >> shift) & 7u); };
        std::vector<std::size_t> counts(8, 0);
        for (std::size_t i = first; i < last; ++i) ++counts[digit(i)];
        if (std::any_of(counts.begin(), counts.end(), [&](std::size_t k) { return k == last - first; })) return run(first, last, level + 1);
        const std::vector<std::size_t> starts = flagSort(first, counts, digit, [&](std::size_t i, std::size_t j) { swap(i, j); });
        for (std::size_t d = 0; d < 8; ++d) run(starts[d], starts[d + 1], level + 1);
    }
};

// A thread's scratch for sorting one cell: its Morton codes and, for cells up to
// kMaxScratchCell particles, an index and a column's worth of bytes.
struct CellScratch {
    std::vector<std::uint32_t> keys, keys2, index, index2;
    std::vector<unsigned char> bytes;
};
constexpr std::size_t kMaxScratchCell = std::size_t{1} << 20;

// Moves column `v` of [first, first + n) into the order `index` gives, through `bytes`.
template <class T>
void permuteColumn(T* v, std::size_t first, const std::vector<std::uint32_t>& index, std::vector<unsigned char>& bytes) {
    if (!v) return;
    const std::size_t n = index.size();
    bytes.resize(n * sizeof(T));
    T* tmp = reinterpret_cast<T*>(bytes.data());
    for (std::size_t i = 0; i < n; ++i) tmp[i] = v[first + index[i]];
    std::copy(tmp, tmp + n, v + first);
}

// Morton order of one cell. Up to kMaxScratchCell particles (all cells but pathological ones):
// the codes computed once, an LSD radix sort of (code, index) in the thread's scratch (the cell
// fits in cache), runs of equal codes by position (so the order does not depend on the order
// before, and so not on the thread count), then each column permuted through the scratch.
// Larger cells: in place (MortonSort), with no scratch the size of the cell.
void mortonSort(const Columns& c, const Binning& bin, std::size_t first, std::size_t last, CellScratch& sc) {
    const std::size_t n = last - first;
    sc.keys.resize(n);
    for (std::size_t i = first; i < last; ++i) sc.keys[i - first] = bin.mortonOf(c.pos[i]);
    if (n > kMaxScratchCell) {
        MortonSort{c, sc.keys.data(), first}.run(first, last, 0);
        return;
    }
    sc.index.resize(n);
    for (std::size_t i = 0; i < n; ++i) sc.index[i] = static_cast<std::uint32_t>(i);
    sc.keys2.resize(n);
    sc.index2.resize(n);
    constexpr int kDigit = 9;  // two passes cover the 18-bit codes
    std::array<std::uint32_t, 1u << kDigit> count{};
    for (int shift = 0; shift < 3 * kMortonBits; shift += kDigit) {
        count.fill(0);
        for (std::uint32_t k : sc.keys) ++count[(k >> shift) & ((1u << kDigit) - 1)];
        if (std::any_of(count.begin(), count.end(), [n](std::uint32_t k) { return k == n; })) continue;
        std::uint32_t sum = 0;
        for (std::uint32_t& k : count) sum += std::exchange(k, sum);
        for (std::size_t i = 0; i < n; ++i) {
            const std::uint32_t slot = count[(sc.keys[i] >> shift) & ((1u << kDigit) - 1)]++;
            sc.keys2[slot] = sc.keys[i];
            sc.index2[slot] = sc.index[i];
        }
        sc.keys.swap(sc.keys2);
        sc.index.swap(sc.index2);
    }
    for (std::size_t a = 0; a < n;) {  // ties by position
        std::size_t b = a + 1;
        while (b < n && sc.keys[b] == sc.keys[a]) ++b;
        if (b - a > 1 && b - a <= kMaxTieRun)
            for (std::size_t i = a + 1; i < b; ++i)
                for (std::size_t j = i; j > a && lessByPosition(c.pos[first + sc.index[j]], c.pos[first + sc.index[j - 1]]); --j) std::swap(sc.index[j], sc.index[j - 1]);
        a = b;
    }
    permuteColumn(c.pos, first, sc.index, sc.bytes);
    permuteColumn(c.type, first, sc.index, sc.bytes);
    permuteColumn(c.radius, first, sc.index, sc.bytes);
    permuteColumn(c.colour, first, sc.index, sc.bytes);
    permuteColumn(c.scalar, first, sc.index, sc.bytes);
    permuteColumn(c.key, first, sc.index, sc.bytes);
}

// The box of n centres (float min and max, exact), a slice a thread.
protocol::Box3 centreBoxOf(const glm::vec3* p, std::size_t n, unsigned threads) {
    std::vector<glm::vec3> lo(threads, p[0]), hi(threads, p[0]);
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t)
        pool.emplace_back([&, t] {
            glm::vec3 l = p[0], h = p[0];  // locals: the threads' slots share a cache line
            for (std::size_t i = n * t / threads; i < n * (t + 1) / threads; ++i) {
                l = glm::min(l, p[i]);
                h = glm::max(h, p[i]);
            }
            lo[t] = l;
            hi[t] = h;
        });
    for (std::thread& th : pool) th.join();
    for (unsigned t = 1; t < threads; ++t) {
        lo[0] = glm::min(lo[0], lo[t]);
        hi[0] = glm::max(hi[0], hi[t]);
    }
    return protocol::Box3{glm::dvec3(lo[0]), glm::dvec3(hi[0])};
}

// Sorts [first, last), whose cells are in [cellLo, cellHi), by cell. With more than one thread
// the range is first split at the cell where half the particles are before it: each half is
// partitioned on its own thread, the two middle parts swapped by a rotation, and each side
// sorted on its own threads. `counts` are the particles of each cell.
void sortByCell(const Columns& c, const Binning& bin, std::size_t first, std::size_t last, std::uint32_t cellLo, std::uint32_t cellHi,
                const std::vector<std::size_t>& counts, unsigned threads) {
    const std::size_t n = last - first;
    if (n < 2 || cellHi - cellLo < 2) return;
    if (threads > 1 && n > 4096) {
        std::uint32_t m = cellLo;
        std::size_t below = 0;
        while (m < cellHi && below + counts[m] <= n / 2) below += counts[m++];
        if (m == cellLo) below += counts[m++];  // at least one cell a side
        if (m < cellHi && below > 0 && below < n) {
            const std::size_t mid = first + n / 2;
            auto partition = [&](std::size_t lo, std::size_t hi) {  // Hoare: [lo, p) below m, [p, hi) not
                while (true) {
                    while (lo < hi && bin.cellOf(c.pos[lo]) < m) ++lo;
                    while (lo < hi && bin.cellOf(c.pos[hi - 1]) >= m) --hi;
                    if (lo >= hi) return lo;
                    c.swap(lo++, --hi);
                }
            };
            std::size_t p0 = 0;
            std::thread left([&] { p0 = partition(first, mid); });
            const std::size_t p1 = partition(mid, last);
            left.join();
            // [first, p0) below, [p0, mid) not, [mid, p1) below, [p1, last) not. The order inside
            // each side does not matter (it is sorted next): swapping the shorter of the middle
            // two with the far end of the other puts every "below" before `split`. Half a thread.
            const std::size_t k = std::min(mid - p0, p1 - mid);
            const std::size_t from = p0, to = p1 - k;
            std::thread swapper([&] {
                for (std::size_t i = 0; i < k / 2; ++i) c.swap(from + i, to + i);
            });
            for (std::size_t i = k / 2; i < k; ++i) c.swap(from + i, to + i);
            swapper.join();
            const std::size_t split = first + below;
            const unsigned half = threads / 2;
            std::thread lower([&] { sortByCell(c, bin, first, split, cellLo, m, counts, half); });
            sortByCell(c, bin, split, last, m, cellHi, counts, threads - half);
            lower.join();
            return;
        }
    }
    auto swap = [&](std::size_t i, std::size_t j) { c.swap(i, j); };
    const std::vector<std::size_t> local(counts.begin() + cellLo, counts.begin() + cellHi);
    flagSort(first, local, [&](std::size_t i) { return static_cast<std::size_t>(bin.cellOf(c.pos[i]) - cellLo); }, swap);
}

// A block's box: its centres' box grown by its largest radius, and a few ulps more, so that
// float rounding never shrinks it below the spheres.
BlockBox paddedBlock(const glm::vec3& lo, const glm::vec3& hi, float radius) {
    const float scale = std::max({glm::length(lo), glm::length(hi), radius});
    const float pad = radius + 4e-7f * scale;
    return {lo - glm::vec3(pad), hi + glm::vec3(pad)};
}

// Returns to the system the whole pages of the array at `base` before byte `upTo`; `released`
// (an address, 0 at first) is where the pages returned so far end. The array stays allocated (and
// is freed whole later); those pages read as zero.
void releasePages(const char* base, std::uintptr_t& released, std::size_t upTo) {
    const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
    const auto start = reinterpret_cast<std::uintptr_t>(base);
    const std::uintptr_t from = std::max(released, (start + page - 1) / page * page), to = (start + upTo) / page * page;
    if (to <= from) return;
    ::madvise(reinterpret_cast<void*>(from), to - from, MADV_DONTNEED);
    released = to;
}

} // namespace

glm::ivec3 gridShapedTo(const protocol::Box3& box, std::size_t cells) {
    glm::dvec3 size = box.size();
    const double longest = std::max({size.x, size.y, size.z, 1e-300});
    for (int a = 0; a < 3; ++a) size[a] = std::max(size[a], longest * 1e-3);  // flat data: one layer
    const double edge = std::cbrt(size.x * size.y * size.z / static_cast<double>(std::max<std::size_t>(cells, 1)));
    glm::ivec3 r;
    for (int a = 0; a < 3; ++a) r[a] = static_cast<int>(std::clamp(std::lround(size[a] / edge), 1l, 1024l));
    return r;
}

std::optional<GridSpec> parseGridSpec(std::string_view text) {
    GridSpec spec;
    if (text == "auto") {
        spec.shaped = true;
        return spec;
    }
    const std::string s(text);
    int x = 0, y = 0, z = 0;
    char tail = 0;
    if (std::sscanf(s.c_str(), "%dx%dx%d%c", &x, &y, &z, &tail) == 3) spec.resolution = {x, y, z};
    else if (std::sscanf(s.c_str(), "%d%c", &x, &tail) == 1) spec.resolution = glm::ivec3(x);
    else return std::nullopt;
    if (glm::any(glm::lessThan(spec.resolution, glm::ivec3(1))) || glm::any(glm::greaterThan(spec.resolution, glm::ivec3(1024)))) return std::nullopt;
    return spec;
}

std::string GridSpec::describe() const {
    return shaped ? "auto" : std::to_string(resolution.x) + "x" + std::to_string(resolution.y) + "x" + std::to_string(resolution.z);
}

namespace {

// Cell counts, a slice of the set a thread.
std::vector<std::size_t> countByCell(const ParticleSet& set, const Binning& bin, std::size_t cellCount, unsigned threads) {
    const std::size_t n = set.size();
    std::vector<std::vector<std::size_t>> partial(threads, std::vector<std::size_t>(cellCount, 0));
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t)
        pool.emplace_back([&, t] {
            for (std::size_t i = n * t / threads; i < n * (t + 1) / threads; ++i) ++partial[t][bin.cellOf(set.positions[i])];
        });
    for (std::thread& th : pool) th.join();
    std::vector<std::size_t> counts(cellCount, 0);
    for (const auto& p : partial)
        for (std::size_t c = 0; c < cellCount; ++c) counts[c] += p[c];
    return counts;
}

// Cell ranges and block numbers, known before the cells are finished; returns the non-empty
// cells in particle order and sets `blocks` to the number of blocks.
std::vector<std::uint32_t> layOutCells(std::vector<GridCell>& cells, const std::vector<std::size_t>& counts, std::size_t& blocks) {
    std::vector<std::uint32_t> tasks;
    blocks = 0;
    for (std::size_t c = 0, next = 0; c < cells.size(); ++c) {
        GridCell& cell = cells[c];
        cell.begin = next;
        cell.count = counts[c];
        cell.firstBlock = blocks;
        next += counts[c];
        if (cell.count == 0) continue;
        tasks.push_back(static_cast<std::uint32_t>(c));
        blocks += (cell.count + kBlockParticles - 1) / kBlockParticles;
    }
    return tasks;
}

// Finishing the cells: each in Morton order, then its block boxes (and lattices) and its box.
struct CellFinisher {
    ParticleSet& set;
    const Columns& columns;
    const Binning& bin;
    bool quantize;
    std::vector<GridCell>& cells;
    std::vector<BlockBox>& blocks;
    bool sort;  // false: the cells keep their order (GridBuildOptions::layout)
    std::vector<protocol::Box3> centreBoxes;  // of the centres as they end (moved, when quantized)
    std::vector<double> spreads;              // the cell's blocks' x + y + z extents, summed
    std::vector<QuantizeReport> reports;      // a thread's
    std::vector<CellScratch> scratch;         // a thread's, for one cell at a time

    void finish(std::uint32_t c, unsigned t) {
        QuantizeReport& report = reports[t];
        QuantizedPositions& q = set.quantized;
        GridCell& cell = cells[c];
        const std::size_t i = cell.begin, j = cell.begin + cell.count;
        if (sort) mortonSort(columns, bin, i, j, scratch[t]);
        glm::vec3 cl(std::numeric_limits<float>::max()), ch(std::numeric_limits<float>::lowest());
        float maxRadius = 0;
        double spread = 0;
        for (std::size_t b = i, k = cell.firstBlock; b < j; b += kBlockParticles, ++k) {
            const std::size_t e = std::min<std::size_t>(j, b + kBlockParticles);
            glm::vec3 bl, bh;
            if (quantize) {
                q.boxes[k] = quantizeRun(set, b, e, q.offsets.data(), report, bl, bh);
                q.firstOfBox[k] = static_cast<std::uint32_t>(b);
            } else {
                bl = bh = set.positions[b];
                for (std::size_t p = b; p < e; ++p) {
                    bl = glm::min(bl, set.positions[p]);
                    bh = glm::max(bh, set.positions[p]);
                }
            }
            float br = 0;
            for (std::size_t p = b; p < e; ++p) br = std::max(br, set.radiusOf(p));
            blocks[k] = paddedBlock(bl, bh, br);
            spread += static_cast<double>(bh.x - bl.x) + static_cast<double>(bh.y - bl.y) + static_cast<double>(bh.z - bl.z);
            cl = glm::min(cl, bl);
            ch = glm::max(ch, bh);
            maxRadius = std::max(maxRadius, br);
        }
        cell.bounds = protocol::Box3{glm::dvec3(cl), glm::dvec3(ch)}.inflated(maxRadius);
        centreBoxes[c] = protocol::Box3{glm::dvec3(cl), glm::dvec3(ch)};
        spreads[c] = spread;
    }
};

// Every cell of `tasks` finished on all threads, taken in order. The caller's thread also hands
// each finished prefix of the set to options.finished (the upload) and, quantizing, returns
// the float pages before it (no longer read).
void finishInOrder(CellFinisher& f, const std::vector<std::uint32_t>& tasks, unsigned threads, const GridBuildOptions& options) {
    std::atomic<std::size_t> nextTask{0};
    std::vector<std::uint8_t> done(tasks.size(), 0);
    std::mutex mutex;
    std::condition_variable progressed;
    std::size_t frontier = 0;  // tasks done before the first one that is not
    const char* const floats = reinterpret_cast<const char*>(f.set.positions.data());
    std::uintptr_t released = 0;
    const std::size_t n = f.set.size();
    auto markDone = [&](std::size_t k) {  // under `mutex`
        done[k] = 1;
        while (frontier < tasks.size() && done[frontier]) ++frontier;
        if (f.quantize) {
            const std::size_t upTo = frontier < tasks.size() ? f.cells[tasks[frontier]].begin : n;
            releasePages(floats, released, upTo * sizeof(glm::vec3));
        }
    };
    auto work = [&](unsigned t) {
        for (std::size_t k; (k = nextTask.fetch_add(1)) < tasks.size();) {
            f.finish(tasks[k], t);
            std::lock_guard<std::mutex> lock(mutex);
            markDone(k);
            progressed.notify_all();
        }
    };
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work, t);
    std::size_t reported = 0;  // tasks handed to options.finished
    auto report = [&](bool wait) {
        std::size_t upTo;
        {
            std::unique_lock<std::mutex> lock(mutex);
            if (wait) progressed.wait(lock, [&] { return frontier > reported; });
            upTo = frontier;
        }
        if (upTo > reported && options.finished) {
            const GridCell& last = f.cells[tasks[upTo - 1]];
            options.finished(f.cells[tasks[reported]].begin, last.begin + last.count);
        }
        reported = upTo;
    };
    // The caller's thread: a cell, then whatever became final; at the end, wait for the rest.
    for (std::size_t k; (k = nextTask.load()) < tasks.size();) {
        if (nextTask.compare_exchange_strong(k, k + 1)) {
            f.finish(tasks[k], 0);
            std::lock_guard<std::mutex> lock(mutex);
            markDone(k);
        }
        report(false);
    }
    while (reported < tasks.size()) report(true);
    for (std::thread& th : pool) th.join();
}

} // namespace

CellGrid CellGrid::build(ParticleSet& set, glm::ivec3 resolution, const GridBuildOptions& options) {
    set.checkInvariants();
    if (set.isQuantized()) {
        std::fprintf(stderr, "glyphcast: CellGrid::build needs float positions (quantize after building)\n");
        std::abort();
    }
    CellGrid grid;
    const GridLayout* const layout = options.layout;
    grid.resolution_ = layout ? layout->resolution : glm::clamp(resolution, glm::ivec3(1), glm::ivec3(1024));
    const glm::ivec3 res = grid.resolution_;
    const std::size_t cellCount = static_cast<std::size_t>(res.x) * static_cast<std::size_t>(res.y) * static_cast<std::size_t>(res.z);
    grid.cells_.resize(cellCount);
    const std::size_t n = set.size();
    const unsigned threads = std::clamp(options.threads ? options.threads : std::thread::hardware_concurrency(), 1u, 16u);
    if (layout && (layout->cells.size() != cellCount || (cellCount > 0 && layout->cells.back().begin + layout->cells.back().count != n))) {
        std::fprintf(stderr, "glyphcast: CellGrid::build given a layout of another size\n");
        std::abort();
    }
    if (n == 0) return grid;

    Binning bin;
    const Columns columns(set);
    std::vector<std::size_t> counts(cellCount);
    if (layout) {
        for (std::size_t c = 0; c < cellCount; ++c) counts[c] = layout->cells[c].count;
        grid.sortedLooseness_ = layout->sortedLooseness;
        grid.reuses_ = layout->reuses + 1;
    } else {
        grid.domain_ = centreBoxOf(set.positions.data(), n, threads);  // the grid lives in the set's own frame
        // Index arithmetic in float: positions are float, and a float cell coordinate is exact
        // enough for binning (a particle on a boundary may fall either side; boxes stay tight).
        glm::dvec3 extent = grid.domain_.size();
        for (int a = 0; a < 3; ++a)
            if (!(extent[a] > 0)) extent[a] = 1.0;
        bin.res = res;
        bin.toCell = glm::vec3(glm::dvec3(res) / extent);
        bin.origin = glm::vec3(grid.domain_.lo);
        // Morton steps of the same length on every axis (the longest cell side over 64): on cells
        // of other shapes than cubes, a block of 128 particles is then near a cube in space, not a
        // slab along the long axis, so its box hides behind less of the data.
        const glm::dvec3 cellSize = extent / glm::dvec3(res);
        bin.isotropic = glm::vec3(cellSize / std::max({cellSize.x, cellSize.y, cellSize.z}));
        counts = countByCell(set, bin, cellCount, threads);
        sortByCell(columns, bin, 0, n, 0, static_cast<std::uint32_t>(cellCount), counts, threads);
    }
    std::size_t blocks = 0;
    const std::vector<std::uint32_t> tasks = layOutCells(grid.cells_, counts, blocks);
    grid.nonEmpty_ = tasks.size();
    grid.blocks_.resize(blocks);
    // Quantizing, the offsets go straight into the set (so options.finished can read them) while
    // its float positions are still there; the set holds one or the other again at the end.
    if (options.quantize) {
        set.quantized.offsets.resize(n);
        set.quantized.boxes.resize(blocks);
        set.quantized.firstOfBox.resize(blocks);
    }
    CellFinisher finisher{set,
                          columns,
                          bin,
                          options.quantize,
                          grid.cells_,
                          grid.blocks_,
                          layout == nullptr,
                          std::vector<protocol::Box3>(cellCount),
                          std::vector<double>(cellCount, 0.0),
                          std::vector<QuantizeReport>(threads),
                          std::vector<CellScratch>(threads)};
    finishInOrder(finisher, tasks, threads, options);
    for (const protocol::Box3& b : finisher.centreBoxes) grid.centreBounds_.extend(b);
    for (double s : finisher.spreads) grid.spread_ += s;  // in cell order: the same sum every run
    if (layout) grid.domain_ = grid.centreBounds_;
    else grid.sortedLooseness_ = grid.looseness();

    if (options.quantize) {
        QuantizeReport merged;
        for (const QuantizeReport& r : finisher.reports) {
            merged.largestError = std::max(merged.largestError, r.largestError);
            merged.largestErrorInRadii = std::max(merged.largestErrorInRadii, r.largestErrorInRadii);
        }
        if (options.report) *options.report = merged;
        set.positions = {};  // frees the float array (most of its pages are gone already)
    }
    set.checkInvariants();
    return grid;
}

GridLayout CellGrid::layout() const {
    return GridLayout{resolution_, cells_, sortedLooseness_, reuses_};
}

double CellGrid::looseness() const {
    if (centreBounds_.empty()) return 0;
    const glm::dvec3 e = centreBounds_.size();
    return e.x + e.y + e.z > 0 ? spread_ / (e.x + e.y + e.z) : 0;
}

void CellGrid::refit(const ParticleSet& set) {
    if (set.isQuantized()) {
        std::fprintf(stderr, "glyphcast: CellGrid::refit needs float positions\n");
        std::abort();
    }
    blocks_.clear();
    nonEmpty_ = 0;
    spread_ = 0;
    for (GridCell& cell : cells_) {
        cell.firstBlock = blocks_.size();
        if (cell.count == 0) {
            cell.bounds = protocol::Box3{};
            continue;
        }
        const std::size_t i = cell.begin, j = cell.begin + cell.count;
        glm::vec3 cl = set.positions[i], ch = set.positions[i];
        float maxRadius = 0;
        for (std::size_t k = i; k < j; ++k) {
            cl = glm::min(cl, set.positions[k]);
            ch = glm::max(ch, set.positions[k]);
            maxRadius = std::max(maxRadius, set.radiusOf(k));
        }
        cell.bounds = protocol::Box3{glm::dvec3(cl), glm::dvec3(ch)}.inflated(maxRadius);
        for (std::size_t b = i; b < j; b += kBlockParticles) {
            const std::size_t e = std::min<std::size_t>(j, b + kBlockParticles);
            glm::vec3 bl = set.positions[b], bh = set.positions[b];
            float br = 0;
            for (std::size_t k = b; k < e; ++k) {
                bl = glm::min(bl, set.positions[k]);
                bh = glm::max(bh, set.positions[k]);
                br = std::max(br, set.radiusOf(k));
            }
            blocks_.push_back(paddedBlock(bl, bh, br));
            spread_ += static_cast<double>(bh.x - bl.x) + static_cast<double>(bh.y - bl.y) + static_cast<double>(bh.z - bl.z);
        }
        ++nonEmpty_;
    }
}

} // namespace glyphcast::data