#include "renderer/cpu/SphereTree.h"

#include "renderer/cpu/Parallel.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <thread>

namespace glyphcast::cpu {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Interleaves the low 10 bits of x, y and z (z highest): the cells' Morton order.
std::uint32_t spread3(std::uint32_t v) {
    v &= 0x3ffu;
    v = (v | (v << 16)) & 0x030000ffu;
    v = (v | (v << 8)) & 0x0300f00fu;
    v = (v | (v << 4)) & 0x030c30c3u;
    v = (v | (v << 2)) & 0x09249249u;
    return v;
}

std::uint32_t mortonOf(const glm::ivec3& c) {
    return spread3(static_cast<std::uint32_t>(c.x)) | (spread3(static_cast<std::uint32_t>(c.y)) << 1) | (spread3(static_cast<std::uint32_t>(c.z)) << 2);
}

// Nodes a subtree over `children` items needs: ceil(n / 8) a level up to one.
std::uint32_t nodesOver(std::uint64_t children) {
    std::uint64_t nodes = 0;
    do {
        children = (children + SphereTree::kWidth - 1) / SphereTree::kWidth;
        nodes += children;
    } while (children > 1);
    return static_cast<std::uint32_t>(nodes);
}

std::uint64_t leavesOf(const data::GridCell& cell) {
    std::uint64_t leaves = 0;
    for (std::uint64_t b = 0; b < cell.count; b += data::kBlockParticles) {
        const std::uint64_t n = std::min<std::uint64_t>(data::kBlockParticles, cell.count - b);
        leaves += (n + SphereTree::kLeafParticles - 1) / SphereTree::kLeafParticles;
    }
    return leaves;
}

void clearSlots(SphereTree::Node& n) {
    for (unsigned k = 0; k < SphereTree::kWidth; ++k) {
        for (int a = 0; a < 3; ++a) {
            n.lo[a][k] = kInf;
            n.hi[a][k] = -kInf;
        }
        n.child[k] = SphereTree::kEmpty;
        n.meta[k] = SphereTree::kEmptyMeta;
    }
}

// The box of node `n`'s children, all slots (empty ones hold an inverted box).
void boxOf(const SphereTree::Node& n, glm::vec3& lo, glm::vec3& hi) {
    lo = glm::vec3(kInf);
    hi = glm::vec3(-kInf);
    for (unsigned k = 0; k < SphereTree::kWidth; ++k)
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], n.lo[a][k]);
            hi[a] = std::max(hi[a], n.hi[a][k]);
        }
}

void setSlot(SphereTree::Node& n, unsigned k, std::uint32_t child, std::uint32_t meta, const glm::vec3& lo, const glm::vec3& hi) {
    n.child[k] = child;
    n.meta[k] = meta;
    for (int a = 0; a < 3; ++a) {
        n.lo[a][k] = lo[a];
        n.hi[a][k] = hi[a];
    }
}

unsigned threadsFor(unsigned threads) {
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    return std::min(threads, 16u);
}

} // namespace

SphereTree SphereTree::build(const data::ParticleSet& set, const data::CellGrid& grid, unsigned threads) {
    const auto start = std::chrono::steady_clock::now();
    SphereTree tree;
    tree.layoutCells(grid);
    tree.fitCells(set, grid, threadsFor(threads));
    tree.fitTop();
    tree.buildMs_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return tree;
}

void SphereTree::refit(const data::ParticleSet& set, const data::CellGrid& grid, unsigned threads) {
    const auto start = std::chrono::steady_clock::now();
    fitCells(set, grid, threadsFor(threads));
    fitTop();
    buildMs_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

bool SphereTree::fits(const data::CellGrid& grid) const {
    if (layout_.size() != 2 * grid.cells().size()) return false;
    for (std::size_t c = 0; c < grid.cells().size(); ++c)
        if (layout_[2 * c] != grid.cells()[c].begin || layout_[2 * c + 1] != grid.cells()[c].count) return false;
    return true;
}

// The cells' subtrees in the cells' Morton order, each given its nodes' range; then the top
// levels' count. Boxes and children are written by fitCells and fitTop.
void SphereTree::layoutCells(const data::CellGrid& grid) {
    const glm::ivec3 res = grid.resolution();
    std::vector<std::pair<std::uint32_t, std::uint32_t>> order;  // (Morton code, cell)
    layout_.clear();
    for (std::size_t c = 0; c < grid.cells().size(); ++c) {
        const data::GridCell& cell = grid.cells()[c];
        layout_.push_back(cell.begin);
        layout_.push_back(cell.count);
        if (cell.count == 0) continue;
        const int x = static_cast<int>(c % static_cast<std::size_t>(res.x));
        const int y = static_cast<int>(c / static_cast<std::size_t>(res.x) % static_cast<std::size_t>(res.y));
        const int z = static_cast<int>(c / (static_cast<std::size_t>(res.x) * static_cast<std::size_t>(res.y)));
        order.emplace_back(mortonOf({x, y, z}), static_cast<std::uint32_t>(c));
    }
    std::sort(order.begin(), order.end());
    cellTrees_.clear();
    std::uint64_t nodes = 0;
    for (const auto& [code, c] : order) {
        const std::uint32_t count = nodesOver(leavesOf(grid.cells()[c]));
        cellTrees_.push_back({c, static_cast<std::uint32_t>(nodes), count});
        nodes += count;
    }
    topFirst_ = static_cast<std::uint32_t>(nodes);
    if (cellTrees_.size() > 1) nodes += nodesOver(cellTrees_.size());
    if (nodes >= kEmpty) throw std::length_error("too many particles for the CPU renderer's tree");
    nodes_.assign(static_cast<std::size_t>(nodes), Node{});
    root_ = nodes == 0 ? kEmpty : static_cast<std::uint32_t>(nodes - 1);
}

// Each cell's subtree: its leaves (runs of up to kLeafParticles of one block) as the children of
// its first level, then a level of nodes over each 8 nodes of the level below, up to its root.
void SphereTree::fitCells(const data::ParticleSet& set, const data::CellGrid& grid, unsigned threads) {
    const bool quantized = set.isQuantized();
    parallelFor(cellTrees_.size(), threads, [&](std::size_t t, unsigned) {
        const CellTree& ct = cellTrees_[t];
        const data::GridCell& cell = grid.cells()[ct.cell];
        Node* level = nodes_.data() + ct.first;
        std::uint32_t slot = 0, node = 0;
        clearSlots(level[0]);
        for (std::uint64_t b = 0, block = cell.firstBlock; b < cell.count; b += data::kBlockParticles, ++block) {
            const std::uint64_t blockEnd = std::min<std::uint64_t>(cell.count, b + data::kBlockParticles);
            const data::QuantBox* lattice = quantized ? &set.quantized.boxes[block] : nullptr;
            for (std::uint64_t l = b; l < blockEnd; l += kLeafParticles) {
                const std::uint64_t first = cell.begin + l, end = cell.begin + std::min<std::uint64_t>(blockEnd, l + kLeafParticles);
                glm::vec3 lo(kInf), hi(-kInf);
                for (std::uint64_t i = first; i < end; ++i) {
                    const glm::vec3 p = lattice ? lattice->decode(set.quantized.offsets[i]) : set.positions[i];
                    const float r = set.radiusOf(i);
                    lo = glm::min(lo, p - r);
                    hi = glm::max(hi, p + r);
                }
                if (slot == kWidth) {
                    clearSlots(level[++node]);
                    slot = 0;
                }
                setSlot(level[node], slot++, static_cast<std::uint32_t>(first), static_cast<std::uint32_t>(end - first) | static_cast<std::uint32_t>(block << 4), lo,
                        hi);
            }
        }
        // The levels above, each right after the one below.
        std::uint32_t below = ct.first, belowCount = node + 1;
        while (belowCount > 1) {
            const std::uint32_t above = below + belowCount, aboveCount = (belowCount + kWidth - 1) / kWidth;
            for (std::uint32_t k = 0; k < aboveCount; ++k) {
                Node& n = nodes_[above + k];
                clearSlots(n);
                for (unsigned s = 0; s < kWidth && k * kWidth + s < belowCount; ++s) {
                    const std::uint32_t c = below + k * kWidth + s;
                    glm::vec3 lo, hi;
                    boxOf(nodes_[c], lo, hi);
                    setSlot(n, s, c, kInner, lo, hi);
                }
            }
            below = above;
            belowCount = aboveCount;
        }
    });
}

// The top levels over the cells' roots (in the cells' Morton order), the root last.
void SphereTree::fitTop() {
    if (cellTrees_.size() <= 1) return;
    std::vector<std::uint32_t> below;
    for (const CellTree& ct : cellTrees_) below.push_back(ct.first + ct.count - 1);
    std::uint32_t next = topFirst_;
    while (below.size() > 1) {
        std::vector<std::uint32_t> above;
        for (std::size_t k = 0; k < below.size(); k += kWidth) {
            Node& n = nodes_[next];
            clearSlots(n);
            for (unsigned s = 0; s < kWidth && k + s < below.size(); ++s) {
                glm::vec3 lo, hi;
                boxOf(nodes_[below[k + s]], lo, hi);
                setSlot(n, s, below[k + s], kInner, lo, hi);
            }
            above.push_back(next++);
        }
        below = std::move(above);
    }
}

} // namespace glyphcast::cpu
