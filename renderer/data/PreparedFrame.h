#pragma once

#include "renderer/data/CellGrid.h"
#include "renderer/data/ParticleSet.h"
#include "renderer/data/Quantize.h"

#include <glm/vec3.hpp>

#include <memory>

namespace glyphcast::data {

// A scene's particle keys (ParticleSet::keys) both ways: keyOf[i] is the key of the particle at
// (sorted) index i, what a pick reports (the file's id, or its place in the file: `ids`);
// slotOf[k] the index of the particle with key k (kNoSlot: none), for carrying a view's pixel
// owners from one timestep's scene to the next. slotOf is empty when the keys are too sparse
// for it (a key past 4 x the count + 1024): then nothing is carried, and find() searches.
struct SceneKeys {
    static constexpr std::uint32_t kNoSlot = 0xffffffffu;
    ParticleArray<std::uint32_t> keyOf, slotOf;
    bool ids = false;  // keyOf holds the file's ids; else places in the file's timestep
    bool indexed() const { return !slotOf.empty(); }
    std::uint32_t slot(std::uint32_t key) const { return key < slotOf.size() ? slotOf[key] : kNoSlot; }
    // The index of the particle with `key`, through slotOf or (sparse keys) a linear search.
    std::uint32_t find(std::uint32_t key) const;
    std::size_t bytes() const { return (keyOf.size() + slotOf.size()) * sizeof(std::uint32_t); }
};

// The keys of `set` (sorted into its grid: after CellGrid::build), moved out of it, indexed
// (slotOf) when `index` asks and they are dense enough; null when it has none.
std::shared_ptr<const SceneKeys> takeSceneKeys(ParticleSet& set, bool index = true);

// Where each of `keys`'s particles is in `set` (loaded with its keys): order[i] is the row of
// `set` holding keys.keyOf[i]. Empty when `set` does not hold exactly those keys (a particle came
// or went, ids changed). By an index of the keys where they are dense, else by a sorted search.
// `threads` as prepareFrame's. What gathers a timestep into a kept layout's order, and a column
// read apart into its scene's.
ParticleArray<std::uint32_t> rowsInOrder(const ParticleSet& set, const SceneKeys& keys, unsigned threads = 0);

// A timestep made ready for a Scene (gl::Scene) away from the render thread: non-finite
// particles dropped, sorted into its grid, its positions quantized if asked. What is left for
// the render thread is the upload.
struct PreparedFrame {
    ParticleSet set;
    CellGrid grid;
    QuantizeReport quantization;
    std::shared_ptr<const SceneKeys> keys;
    // ParticleSet::typicalRadius of the set as it was given, before the grid sorted it: the
    // first particles in the file's order (what a rank's part of the set is told, and what the
    // CPU reference takes), not those the sort put first.
    float typicalRadius = 1.0f;
    // Host bytes: the particle arrays, the block boxes, the cells and the keys (what
    // gl::Scene::hostBytes counts once it holds them).
    std::size_t hostBytes() const {
        return set.hostBytes() + grid.blocks().size() * sizeof(BlockBox) + grid.cells().size() * sizeof(GridCell) + (keys ? keys->bytes() : 0);
    }
};

// The most particles a scene holds: glyph lists, the id buffer and the owner bitset hold
// particle indices as 32 bits, and id 0 means "no glyph".
inline constexpr std::uint64_t kMaxSceneParticles = 0xfffffffeull;

// Drops the non-finite particles of `set` (float positions) and checks it fits a scene; throws
// std::length_error when it does not.
void checkSceneSize(ParticleSet& set);

// An earlier timestep of the same trajectory, whose order the next may keep: its keys and its
// grid's layout. Atoms move little between timesteps, so gathering a timestep into the last
// one's order by key and recomputing the boxes costs a fraction of a sort (docs/DATA.md).
struct FrameLayout {
    std::shared_ptr<const SceneKeys> keys;
    GridLayout grid;
};

// How far a kept layout may loosen (CellGrid::looseness over that of the sort it came from)
// and how many timesteps may keep it before the particles are sorted again.
inline constexpr double kMaxLayoutLoosening = 1.15;
inline constexpr unsigned kMaxLayoutReuses = 32;

// `threads` builds the grid (0: the machine's hardware threads). With `like`, the set (keys
// kept: LoadOptions::keepKeys) is gathered into its order when it holds the same keys and the
// resolution is the same, and gridded on its layout (grid.reuses() > 0); sorted as without it when the keys differ,
// the layout is used up (kMaxLayoutReuses) or came out too loose (kMaxLayoutLoosening).
// The picture is the same either way (glyph order only breaks equal-depth ties).
// `indexKeys`: takeSceneKeys's `index` (a single timestep needs no index: 4 B a particle less).
PreparedFrame prepareFrame(ParticleSet set, glm::ivec3 gridResolution, PositionStorage positions, unsigned threads = 0, const FrameLayout* like = nullptr,
                           bool indexKeys = true);

} // namespace glyphcast::data
