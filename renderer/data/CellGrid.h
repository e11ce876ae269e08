#pragma once

#include "protocol/Box3.h"
#include "renderer/data/ParticleSet.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace glyphcast::data {

// One cell of the culling grid: a contiguous range of the (reordered) particle arrays and the
// tight box of those particles' spheres (centres inflated by their radii). An empty cell has
// count 0 and an empty box.
struct GridCell {
    std::uint64_t begin = 0;
    std::uint64_t count = 0;
    protocol::Box3 bounds;
    std::uint64_t firstBlock = 0;  // its blocks: [firstBlock, firstBlock + ceil(count / kBlock))
};

// Inside a cell, each run of kBlock consecutive (Morton-ordered, so spatially compact)
// particles is a block with its own tight sphere box, so culling can drop a hidden block with
// one test. Float boxes: they go to the GPU as they are.
inline constexpr std::uint64_t kBlockParticles = 128;
struct BlockBox {
    glm::vec3 lo, hi;
};

// A regular grid over the particle centres' bounding box, for cell-level culling. Building it
// reorders the set so each cell's particles are contiguous (cells in x-fastest order) and, inside
// a cell, in Morton order (spatially sorted glyphs rasterise 1.4-3x faster on llvmpipe).
// A resolution of about `cells` cells in total whose cells are as close to cubes as the box
// allows (a 15^3 grid on a 20 : 1 : 0.5 slab has cells 20 times longer in x than in z).
glm::ivec3 gridShapedTo(const protocol::Box3& box, std::size_t cells = 15 * 15 * 15);

// A grid resolution as users write it: "15", "60x20x10" (1..1024 a side) or "auto" (15^3
// cells shaped to the data by gridShapedTo).
struct GridSpec {
    bool shaped = false;
    glm::ivec3 resolution{15};
    glm::ivec3 resolve(const protocol::Box3& centreBounds) const { return shaped ? gridShapedTo(centreBounds) : resolution; }
    std::string describe() const;
};
std::optional<GridSpec> parseGridSpec(std::string_view text);

struct QuantizeReport;

// A grid's layout without its boxes: the cells' particle ranges. The next timestep of a
// trajectory, its particles gathered into this order by key (atoms move little between
// timesteps), is gridded by keeping it (GridBuildOptions::layout): boxes only, no sort.
struct GridLayout {
    glm::ivec3 resolution{1};
    std::vector<GridCell> cells;  // ranges and first blocks; the boxes are not read
    double sortedLooseness = 0;   // CellGrid::looseness() when the particles were last sorted
    unsigned reuses = 0;          // timesteps gridded on this layout since that sort
};

// How CellGrid::build works: on how many threads, whether it quantizes positions as it goes,
// and what it tells its caller while it runs.
struct GridBuildOptions {
    unsigned threads = 0;   // 0: the machine's hardware threads (at most 16)
    bool quantize = false;  // end with 16-bit positions on a lattice per block (renderer/data/Quantize.h)
    QuantizeReport* report = nullptr;  // with quantize: how far the centres moved
    // Called on the calling thread, in order, for runs [begin, end) of particles whose arrays
    // (and, quantizing, offsets) are final while the other threads go on: a Scene uploads them.
    std::function<void(std::uint64_t begin, std::uint64_t end)> finished;
    // The set is already in this layout's order, as many particles: its ranges are kept and
    // only the boxes (and lattices) are computed. The cells are then no longer a partition of
    // space (a particle that moved stays in its old cell, whose box grows to hold it), which the
    // culling does not need: it reads the boxes only.
    const GridLayout* layout = nullptr;
};

class CellGrid {
public:
    // Reorders `set` in place: by cell (cells in x-fastest index order), then by Morton code
    // inside a cell (ties by position, so every thread count gives the same order). No
    // per-particle temporaries: an in-place bucket sort, split across threads by cell ranges;
    // then the cells' Morton sorts, boxes and lattices on all threads. Quantizing, the float
    // positions' pages are returned as the cells before them are done, so the float and the
    // 16-bit arrays are never both whole. Resolution components are clamped to [1, 1024].
    static CellGrid build(ParticleSet& set, glm::ivec3 resolution = {15, 15, 15}, const GridBuildOptions& options = {});
    // Recomputes the cell and block boxes from set's (float) positions, keeping the ranges:
    // after the positions moved a little (snapped onto quantization lattices).
    void refit(const ParticleSet& set);

    const glm::ivec3& resolution() const { return resolution_; }
    const std::vector<GridCell>& cells() const { return cells_; }
    const std::vector<BlockBox>& blocks() const { return blocks_; }
    std::size_t nonEmptyCells() const { return nonEmpty_; }
    const protocol::Box3& domain() const { return domain_; }
    // The box of the centres as the build left them (quantized: as they moved), exactly what
    // ParticleSet::localCentreBounds() gives, without a pass over the set.
    const protocol::Box3& centreBounds() const { return centreBounds_; }
    // How loose the blocks are: the sum over blocks of their centre boxes' x + y + z extents,
    // over the x + y + z extent of all the centres (so a set that expands as a whole, a crack
    // opening, is not looser for it). A layout kept while the particles move grows looser than
    // a fresh sort would be.
    double looseness() const;
    // Timesteps gridded on this layout since its particles were last sorted (0: sorted by this
    // build; more: GridBuildOptions::layout kept an earlier timestep's).
    unsigned reuses() const { return reuses_; }
    GridLayout layout() const;

private:
    glm::ivec3 resolution_{1};
    protocol::Box3 domain_, centreBounds_;
    std::vector<GridCell> cells_;
    std::vector<BlockBox> blocks_;
    std::size_t nonEmpty_ = 0;
    double spread_ = 0, sortedLooseness_ = 0;
    unsigned reuses_ = 0;
};

} // namespace glyphcast::data