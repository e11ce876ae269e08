#include "renderer/data/CellGrid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

namespace glyphcast {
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

// LSD radix sort of (key, index) pairs by the low `bits` bits of key, 11 bits a pass; passes
// whose digit is the same for every key are skipped. Stable.
void radixSort(ParticleArray<std::uint64_t>& keys, ParticleArray<std::uint32_t>& index, int bits) {
    const std::size_t n = keys.size();
    ParticleArray<std::uint64_t> keys2(n);
    ParticleArray<std::uint32_t> index2(n);
    constexpr int kDigit = 11;
    std::array<std::uint32_t, 1u << kDigit> count{};
    for (int shift = 0; shift < bits; shift += kDigit) {
        count.fill(0);
        for (std::uint64_t k : keys) ++count[(k >> shift) & ((1u << kDigit) - 1)];
        if (std::any_of(count.begin(), count.end(), [n](std::uint32_t c) { return c == n; })) continue;
        std::uint32_t sum = 0;
        for (std::uint32_t& c : count) {
            const std::uint32_t v = c;
            c = sum;
            sum += v;
        }
        for (std::size_t i = 0; i < n; ++i) {
            const std::uint32_t slot = count[(keys[i] >> shift) & ((1u << kDigit) - 1)]++;
            keys2[slot] = keys[i];
            index2[slot] = index[i];
        }
        keys.swap(keys2);
        index.swap(index2);
    }
}

template <class T>
void permute(ParticleArray<T>& v, const ParticleArray<std::uint32_t>& order) {
    if (v.empty()) return;
    ParticleArray<T> out(v.size());
    for (std::size_t i = 0; i < order.size(); ++i) out[i] = v[order[i]];
    v.swap(out);
}

} // namespace

glm::ivec3 gridShapedTo(const Box3& box, std::size_t cells) {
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

CellGrid CellGrid::build(ParticleSet& set, glm::ivec3 resolution) {
    set.checkInvariants();
    if (set.isQuantized()) {
        std::fprintf(stderr, "glyphcast: CellGrid::build needs float positions (quantize after building)\n");
        std::abort();
    }
    CellGrid grid;
    grid.resolution_ = glm::clamp(resolution, glm::ivec3(1), glm::ivec3(1024));
    const glm::ivec3 res = grid.resolution_;
    const std::size_t cellCount = static_cast<std::size_t>(res.x) * static_cast<std::size_t>(res.y) * static_cast<std::size_t>(res.z);
    grid.cells_.resize(cellCount);
    grid.domain_ = set.localCentreBounds();  // the grid lives in the set's own frame
    const std::size_t n = set.size();
    if (n == 0) return grid;

    // Index arithmetic in float: positions are float, and a float cell coordinate is exact
    // enough for binning (a particle on a boundary may fall either side; boxes stay tight).
    const glm::dvec3 lo = grid.domain_.lo;
    glm::dvec3 extent = grid.domain_.size();
    for (int a = 0; a < 3; ++a)
        if (!(extent[a] > 0)) extent[a] = 1.0;
    const glm::vec3 toCell = glm::vec3(glm::dvec3(res) / extent);
    const glm::vec3 origin(lo);
    const glm::vec3 maxCell(res - 1);
    // Morton steps of the same length on every axis (the longest cell side over 64): on cells
    // of other shapes than cubes, a block of 128 particles is then near a cube in space, not a
    // slab along the long axis, so its box hides behind less of the data.
    const glm::dvec3 cellSize = extent / glm::dvec3(res);
    const glm::vec3 isotropic(cellSize / std::max({cellSize.x, cellSize.y, cellSize.z}));
    ParticleArray<std::uint64_t> keys(n);
    ParticleArray<std::uint32_t> order(n);
    for (std::size_t i = 0; i < n; ++i) {
        const glm::vec3 c = glm::clamp((set.positions[i] - origin) * toCell, glm::vec3(0.0f), glm::vec3(res) - 1e-3f);
        const glm::vec3 cell = glm::min(glm::floor(c), maxCell);
        const glm::vec3 frac = (c - cell) * isotropic * static_cast<float>((1 << kMortonBits) - 1);
        const auto cx = static_cast<std::uint32_t>(cell.x), cy = static_cast<std::uint32_t>(cell.y), cz = static_cast<std::uint32_t>(cell.z);
        const std::uint64_t cellIndex = (static_cast<std::uint64_t>(cz) * static_cast<std::uint64_t>(res.y) + cy) * static_cast<std::uint64_t>(res.x) + cx;
        const std::uint32_t morton = spread10(static_cast<std::uint32_t>(frac.x)) | (spread10(static_cast<std::uint32_t>(frac.y)) << 1) |
                                     (spread10(static_cast<std::uint32_t>(frac.z)) << 2);
        keys[i] = (cellIndex << (3 * kMortonBits)) | morton;
        order[i] = static_cast<std::uint32_t>(i);
    }
    int cellBits = 0;
    while ((std::size_t{1} << cellBits) < cellCount) ++cellBits;
    radixSort(keys, order, 3 * kMortonBits + cellBits);

    permute(set.positions, order);
    permute(set.typeIds, order);
    permute(set.radii, order);
    permute(set.colours, order);
    if (set.attribute) permute(set.attribute->values, order);

    // Cell ranges, then their boxes.
    for (std::size_t i = 0; i < n;) {
        const std::size_t cellIndex = static_cast<std::size_t>(keys[i] >> (3 * kMortonBits));
        std::size_t j = i;
        while (j < n && static_cast<std::size_t>(keys[j] >> (3 * kMortonBits)) == cellIndex) ++j;
        grid.cells_[cellIndex].begin = i;
        grid.cells_[cellIndex].count = j - i;
        i = j;
    }
    for (std::size_t c = 0, next = 0; c < cellCount; ++c) {  // empty cells: begin at the next range
        if (grid.cells_[c].count == 0) grid.cells_[c].begin = next;
        else next = grid.cells_[c].begin + grid.cells_[c].count;
    }
    grid.refit(set);
    return grid;
}

void CellGrid::refit(const ParticleSet& set) {
    if (set.isQuantized()) {
        std::fprintf(stderr, "glyphcast: CellGrid::refit needs float positions\n");
        std::abort();
    }
    blocks_.clear();
    nonEmpty_ = 0;
    for (GridCell& cell : cells_) {
        cell.firstBlock = blocks_.size();
        if (cell.count == 0) {
            cell.bounds = Box3{};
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
        cell.bounds = Box3{glm::dvec3(cl), glm::dvec3(ch)}.inflated(maxRadius);
        for (std::size_t b = i; b < j; b += kBlockParticles) {
            const std::size_t e = std::min<std::size_t>(j, b + kBlockParticles);
            glm::vec3 bl = set.positions[b], bh = set.positions[b];
            float br = 0;
            for (std::size_t k = b; k < e; ++k) {
                bl = glm::min(bl, set.positions[k]);
                bh = glm::max(bh, set.positions[k]);
                br = std::max(br, set.radiusOf(k));
            }
            // Float rounding must not shrink the box below the spheres: pad by a few ulps.
            const float scale = std::max({glm::length(bl), glm::length(bh), br});
            const float pad = br + 4e-7f * scale;
            blocks_.push_back({bl - glm::vec3(pad), bh + glm::vec3(pad)});
        }
        ++nonEmpty_;
    }
}

} // namespace glyphcast
