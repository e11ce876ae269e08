#pragma once

#include "renderer/data/CellGrid.h"
#include "renderer/data/ParticleSet.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace glyphcast::cpu {

// The CPU ray caster's bounding volume hierarchy over a scene's spheres, laid on the order the
// grid already gave them (docs/RENDERING.md, "The CPU renderer"). Nothing is copied or
// reordered: a leaf is a run of up to kLeafParticles consecutive particles of one grid block (a
// Morton-ordered clump), so it names its first particle and its block (whose lattice decodes
// 16-bit positions). Nodes are 8 wide, their children's boxes laid out lane by lane for one
// 8-lane test; each cell's leaves are grouped into its own subtree in their Morton order, and
// the cells' subtrees in the Morton order of the cells, so every node is a compact clump of
// space. Boxes hold the spheres at their loaded radii; a frame that draws them larger grows
// every box by the largest growth (as the GL path's culling does).
class SphereTree {
public:
    static constexpr unsigned kLeafParticles = 8;
    static constexpr unsigned kWidth = 8;
    static constexpr std::uint32_t kEmpty = 0xffffffffu;  // a slot with no child (its box is empty)

    // 256 B: six box planes of eight children, then what each child is. meta's low 4 bits: 0 an
    // inner node (child: its index), 1..8 a leaf of that many particles (child: the first one),
    // 15 an empty slot; its other bits the leaf's grid block.
    struct alignas(32) Node {
        float lo[3][kWidth];
        float hi[3][kWidth];
        std::uint32_t child[kWidth];
        std::uint32_t meta[kWidth];
    };
    static_assert(sizeof(Node) == 256);
    static constexpr std::uint32_t kInner = 0, kEmptyMeta = 15;
    static std::uint32_t leafCount(std::uint32_t meta) { return meta & 15u; }
    static std::uint32_t leafBlock(std::uint32_t meta) { return meta >> 4; }

    // Topology from the grid, boxes from the set's positions and radii (float or 16-bit), on
    // `threads` threads (0: the machine's, at most 16). `set` must be the one the grid sorted.
    static SphereTree build(const data::ParticleSet& set, const data::CellGrid& grid, unsigned threads = 0);
    // The boxes again from the set's current positions, the topology kept: a timestep gridded on
    // the last one's layout (the same cells and blocks, particles moved a little).
    void refit(const data::ParticleSet& set, const data::CellGrid& grid, unsigned threads = 0);
    // Whether `grid` has the layout this tree was built on (its cells' ranges and blocks).
    bool fits(const data::CellGrid& grid) const;

    const std::vector<Node>& nodes() const { return nodes_; }
    std::uint32_t root() const { return root_; }  // kEmpty for an empty set
    bool empty() const { return root_ == kEmpty; }
    std::size_t bytes() const { return nodes_.size() * sizeof(Node) + layout_.size() * sizeof(std::uint64_t); }
    double buildMs() const { return buildMs_; }

private:
    struct CellTree {
        std::uint32_t cell = 0;   // the grid cell
        std::uint32_t first = 0;  // its nodes: [first, first + count), its root last
        std::uint32_t count = 0;
    };
    void layoutCells(const data::CellGrid& grid);
    void fitCells(const data::ParticleSet& set, const data::CellGrid& grid, unsigned threads);
    void fitTop();

    std::vector<Node> nodes_;           // every cell's subtree, then the top levels, the root last
    std::vector<CellTree> cellTrees_;   // in the cells' Morton order
    std::uint32_t topFirst_ = 0;        // the top levels' nodes start here
    std::vector<std::uint64_t> layout_; // (begin, count) of each cell, to tell a kept layout
    std::uint32_t root_ = kEmpty;
    double buildMs_ = 0.0;
};

} // namespace glyphcast::cpu
