#pragma once

#include "protocol/Box3.h"
#include "renderer/data/LargeAllocator.h"

#include <glm/vec3.hpp>
#include <glm/gtc/type_precision.hpp>
#include <glm/vec4.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace glyphcast::data {

// What every particle of one type shares.
struct ParticleType {
    std::string name;
    float radius = 1.0f;
    glm::u8vec4 colour{200, 200, 200, 255};
};

// A scalar per particle that the scene colours by (through a colour map over [min, max]).
struct ParticleAttribute {
    std::string name;
    ParticleArray<float> values;
    float min = 0.0f;
    float max = 1.0f;

    // An empty column whose range grows with append().
    static ParticleAttribute accumulating(std::string name, std::size_t reserve = 0);
    // Appends a value; NaN and Inf are kept (drawn grey) but do not widen the range.
    void append(float v);
    // After the last append: an empty or all-NaN column gets the range [0, 0].
    void finishRange();
};

// One lattice of quantized positions: decoded = lo + vec3(q) * step for q in [0, 65535]^3.
// Each step is a power of two and lo a multiple of it, so the decode is exact in float, in any
// order of operations (a fused multiply-add gives the same): the GPU and the CPU see bit-identical
// positions. Goes to the GPU as 6 floats.
struct QuantBox {
    glm::vec3 lo{0.0f};
    glm::vec3 step{1.0f};
    glm::vec3 decode(glm::u16vec3 q) const { return lo + glm::vec3(q) * step; }
};

// Positions stored as three 16-bit offsets (6 B a particle instead of 12), each run of particles
// on its own lattice: a Scene quantizes on its grid's blocks (runs of up to 128 spatially close
// particles), so the lattice step is about the block's extent / 65535. Built by
// quantizePositions (renderer/data/Quantize.h).
struct QuantizedPositions {
    ParticleArray<glm::u16vec3> offsets;
    std::vector<QuantBox> boxes;
    std::vector<std::uint32_t> firstOfBox;  // particle index where each box's run begins (ascending)

    std::size_t size() const { return offsets.size(); }
    std::size_t boxOf(std::size_t i) const {
        return static_cast<std::size_t>(std::upper_bound(firstOfBox.begin(), firstOfBox.end(), i) - firstOfBox.begin()) - 1;
    }
    // Calls f(i, position) for every particle in order (a linear walk, no search).
    template <class F>
    void forEach(F&& f) const {
        for (std::size_t b = 0; b < boxes.size(); ++b) {
            const std::size_t end = b + 1 < boxes.size() ? firstOfBox[b + 1] : offsets.size();
            for (std::size_t i = firstOfBox[b]; i < end; ++i) f(i, boxes[b].decode(offsets[i]));
        }
    }
};

// One frame of particles, holding only what the scene needs: float32 positions, a one-byte
// type index (absent when there is a single type), and per-type radius and colour. Per-particle
// radius, colour or a scalar attribute are held only when the source has them and the load
// options ask for them.
//
// Invariants (checkInvariants): types is non-empty and has at most 256 entries; positions or
// quantized is empty; typeIds, radii, colours, keys and attribute->values are each empty or exactly
// size() long; every type id indexes `types`; quantized has a box per run, the first at 0.
// A position a loader may keep: finite and within float's range once it is a float (a double
// past FLT_MAX converts with undefined behaviour). Others are skipped and counted, as NaN is.
inline bool fitsFloat(const glm::dvec3& p) {
    constexpr double kMax = 3.4028234663852886e38;  // FLT_MAX
    return std::abs(p.x) <= kMax && std::abs(p.y) <= kMax && std::abs(p.z) <= kMax;  // false for NaN too
}

// The simulation cell a file gives (world coordinates): a corner and three edge vectors, a
// parallelepiped (LAMMPS's orthogonal and triclinic boxes, GROMACS's box vectors). What the
// view's cell outline draws.
struct SimulationCell {
    glm::dvec3 corner{0.0};
    std::array<glm::dvec3, 3> edges{};
    bool operator==(const SimulationCell&) const = default;
};

// What one rank's part of a bigger set (renderer/dist) is drawn with: the whole set's, so that
// every rank's part gets one projection (fitted to the whole set's bounds), one occlusion reach
// and one cell outline, as one process drawing the whole set would.
struct WholeSetFacts {
    protocol::Box3 localBounds;   // the whole set's spheres relative to origin, as gl::Scene::bounds of it
    protocol::Box3 sphereBounds;  // in world coordinates (ParticleSet::sphereBounds of it)
    float typicalRadius = 1.0f;   // ParticleSet::typicalRadius of it
    std::uint64_t particles = 0;
};

// What a loader that read one share of a timestep (LoadOptions::share) leaves to the merge of
// every share's (dist::finishShare): the set it returns holds the share's kept rows in file
// order, its type table as the share alone met it (not compacted), keys that are file ids or
// places counted from the share's first row, and its colour range as it accumulated (not
// finished).
struct ShareFacts {
    std::uint64_t rows = 0;  // the timestep's rows this share read, the skipped ones counted
    // Types numbered in order of first appearance of their names (element names): merged by name
    // in share order and made with typeForElementName(name, index, elementScale). Else numbered
    // by the file (a type column, MMPLD's lists): every share's table is a prefix of the longest.
    bool namedTypes = false;
    float elementScale = 1.0f;
    std::vector<std::string> names;  // namedTypes: the names the share met, by its type ids
    // Per type of the share's table: the sum of its particles' own radii and the rows it came
    // from, whose mean over every share becomes the type's radius (no rows: the type keeps its
    // radius). Empty where the types' radii are the loader's alone.
    std::vector<double> radiusSum;
    std::vector<std::uint64_t> radiusRows;
    bool keysLost = false;  // an id did not fit a key: the merged keys are places among those kept
};

struct ParticleSet {
    // World position = origin + positions[i]. Loaders set an origin near data far from (0, 0, 0)
    // (a LAMMPS box centred at 1e7, say), so that float32 keeps sub-radius precision there; the
    // renderer works relative to it (FrameRenderer moves the camera into the set's frame).
    glm::dvec3 origin{0.0};
    std::optional<SimulationCell> cell;  // where the file names one
    // Float positions, or (after quantizePositions) none here and 16-bit ones in `quantized`.
    ParticleArray<glm::vec3> positions;
    QuantizedPositions quantized;
    ParticleArray<std::uint8_t> typeIds;
    std::vector<ParticleType> types{ParticleType{}};
    ParticleArray<float> radii;
    ParticleArray<glm::u8vec4> colours;
    std::optional<ParticleAttribute> attribute;
    // The particle's key across a trajectory's timesteps (LAMMPS id, else its place in the
    // file), kept only when the load asks (LoadOptions::keepKeys): a Scene maps last timestep's
    // pixel owners to this one's through them (gl::Scene::keys()), and a pick names the particle
    // by it. keysAreIds: they are the file's ids; else 0-based places in the file's timestep,
    // counting the rows skipped as non-finite.
    ParticleArray<std::uint32_t> keys;
    bool keysAreIds = false;

    // Particles the loader dropped because a coordinate was NaN or Inf.
    std::uint64_t skippedNonFinite = 0;
    // A part of a bigger set: that set's facts (nullopt: this set is whole).
    std::optional<WholeSetFacts> whole;
    // One share of a timestep as a loader read it, before the shares' merge (nullopt: not a share).
    std::optional<ShareFacts> share;

    std::size_t size() const { return quantized.size() > 0 ? quantized.size() : positions.size(); }
    bool isQuantized() const { return quantized.size() > 0; }
    // Particle i's position, in either storage (a binary search over the lattices when quantized).
    glm::vec3 positionOf(std::size_t i) const { return isQuantized() ? quantized.boxes[quantized.boxOf(i)].decode(quantized.offsets[i]) : positions[i]; }
    // Calls f(i, position) for every particle in order, in either storage.
    template <class F>
    void forEachPosition(F&& f) const {
        if (isQuantized()) quantized.forEach(f);
        else
            for (std::size_t i = 0; i < positions.size(); ++i) f(i, positions[i]);
    }
    std::uint32_t typeOf(std::size_t i) const { return typeIds.empty() ? 0u : typeIds[i]; }
    float radiusOf(std::size_t i) const { return radii.empty() ? types[typeOf(i)].radius : radii[i]; }
    float maxRadius() const;
    // A radius typical of the set (the mean of its first 4096 particles'): what the ambient
    // occlusion's reach is measured in.
    float typicalRadius() const;

    // Bounds of the particle centres, and of the spheres (centres inflated by their radii), in
    // world coordinates; the local ones are relative to `origin` (what the renderer uses).
    protocol::Box3 centreBounds() const;
    protocol::Box3 sphereBounds() const;
    protocol::Box3 localCentreBounds() const;
    protocol::Box3 localSphereBounds() const;

    // Bytes held on the host for the particles (not counting the per-type table).
    std::size_t hostBytes() const;
    double bytesPerParticle() const;

    // Per-particle arrays (float positions, typeIds, radii, colours, keys, the attribute), those
    // the set holds: particles [from, from + count) moved down to `to` (to <= from), and every
    // array cut to `n`. What parallel loaders do after their runs (ParallelText.h).
    void moveParticles(std::size_t from, std::size_t to, std::size_t count);
    void truncateParticles(std::size_t n);
    // Keeps the particles whose `keep(i, position)` is true, in order (float positions only).
    template <class Keep>
    void keepParticles(Keep&& keep) {
        std::size_t kept = 0;
        for (std::size_t i = 0; i < positions.size(); ++i)
            if (keep(i, positions[i])) {
                if (kept != i) moveParticles(i, kept, 1);
                ++kept;
            }
        truncateParticles(kept);
    }
    // The facts of this set as a whole (WholeSetFacts), before it is cut into parts.
    WholeSetFacts wholeFacts() const;

    // Drops typeIds when only one type is in use and re-indexes types to those in use.
    void compactTypes();
    // The same with the types in use given (used[t] != 0): what every share of a timestep does
    // with the whole timestep's, so that each gets the one type table.
    void compactTypes(const std::array<std::uint8_t, 256>& used);
    // Removes particles whose position or own radius is NaN or Inf (or whose radius is
    // negative), counting them in skippedNonFinite. Loaders skip them as they read; this is
    // for sets built in code, and what a Scene does to whatever it is given. Linear, in place.
    // Float positions only (quantized ones are finite by construction).
    void dropNonFinite();

    // Aborts with a message when an invariant is broken: that is a loader bug, not bad input.
    void checkInvariants() const;
};

// Keys for a set the loader gave none (LoadOptions::keepKeys asked, but a set built in code, or
// an id past 32 bits): the particles' places among those kept. What the server does to every
// timestep, so a pick can name the particle and a trajectory carry its owners (gl::Scene::keys).
void keepPlacesAsKeys(ParticleSet& set);

// Colours and radii used when a format names elements or numbers its types.
glm::u8vec4 categoricalColour(std::size_t index);

} // namespace glyphcast::data