#pragma once

#include "protocol/Box3.h"
#include "renderer/data/LargeAllocator.h"

#include <glm/vec3.hpp>
#include <glm/gtc/type_precision.hpp>
#include <glm/vec4.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace glyphcast {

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

// One frame of particles, holding only what the scene needs: float32 positions, a one-byte
// type index (absent when there is a single type), and per-type radius and colour. Per-particle
// radius, colour or a scalar attribute are held only when the source has them and the load
// options ask for them.
//
// Invariants (checkInvariants): types is non-empty and has at most 256 entries; typeIds, radii,
// colours and attribute->values are each empty or exactly positions.size() long; every type id
// indexes `types`.
struct ParticleSet {
    // World position = origin + positions[i]. Loaders set an origin near data far from (0, 0, 0)
    // (a LAMMPS box centred at 1e7, say), so that float32 keeps sub-radius precision there; the
    // renderer works relative to it (FrameRenderer moves the camera into the set's frame).
    glm::dvec3 origin{0.0};
    ParticleArray<glm::vec3> positions;
    ParticleArray<std::uint8_t> typeIds;
    std::vector<ParticleType> types{ParticleType{}};
    ParticleArray<float> radii;
    ParticleArray<glm::u8vec4> colours;
    std::optional<ParticleAttribute> attribute;

    // Particles the loader dropped because a coordinate was NaN or Inf.
    std::uint64_t skippedNonFinite = 0;

    std::size_t size() const { return positions.size(); }
    std::uint32_t typeOf(std::size_t i) const { return typeIds.empty() ? 0u : typeIds[i]; }
    float radiusOf(std::size_t i) const { return radii.empty() ? types[typeOf(i)].radius : radii[i]; }
    float maxRadius() const;

    // Bounds of the particle centres, and of the spheres (centres inflated by their radii), in
    // world coordinates; the local ones are relative to `origin` (what the renderer uses).
    Box3 centreBounds() const;
    Box3 sphereBounds() const;
    Box3 localCentreBounds() const;
    Box3 localSphereBounds() const;

    // Bytes held on the host for the particles (not counting the per-type table).
    std::size_t hostBytes() const;
    double bytesPerParticle() const;

    // Drops typeIds when only one type is in use and re-indexes types to those in use.
    void compactTypes();
    // Removes particles whose position or own radius is NaN or Inf (or whose radius is
    // negative), counting them in skippedNonFinite. Loaders skip them as they read; this is
    // for sets built in code, and what a Scene does to whatever it is given. Linear, in place.
    void dropNonFinite();

    // Aborts with a message when an invariant is broken: that is a loader bug, not bad input.
    void checkInvariants() const;
};

// Colours and radii used when a format names elements or numbers its types.
glm::u8vec4 categoricalColour(std::size_t index);

} // namespace glyphcast
