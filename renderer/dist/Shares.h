#pragma once

// Reading a timestep in shares (docs/DISTRIBUTED.md): each MPI rank reads one share of the
// timestep's rows (data::LoadOptions::share: a byte range of a LAMMPS dump's atom lines, a run
// of an MMPLD frame's particles), and what a share alone cannot know (the type table of names met
// in other shares, the types' mean radii, where its rows begin among the timestep's, the colour
// range, which types are in use, the whole timestep's bounds and typical radius) is merged from
// every share's summary. After the merge, share k of n holds exactly the particles that one
// process reading the timestep whole holds at places [first, first + kept), with the same type
// table, keys and colour range. No MPI here: dist::loadShares (Ranks.h) moves the summaries.

#include "renderer/data/ParticleSet.h"
#include "renderer/data/ParticleSource.h"

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace glyphcast::dist {

// What a share tells the other shares (every field a merge reads).
struct ShareSummary {
    std::uint64_t rows = 0, kept = 0, skipped = 0;
    bool keysLost = false, keysAreIds = false;
    bool namedTypes = false;
    float elementScale = 1.0f;
    std::vector<std::string> names;         // namedTypes: by the share's type ids
    std::vector<data::ParticleType> types;  // the share's table (numbered types: a prefix of the longest)
    std::vector<double> radiusSum;
    std::vector<std::uint64_t> radiusRows;
    std::array<std::uint8_t, 256> used{};   // the share's type ids its kept particles have
    bool hasAttribute = false;
    float attributeMin = 0, attributeMax = 0;  // as accumulated (min > max: no finite value)
};

// The summary of a share as its loader returned it (share.share set).
ShareSummary summarize(const data::ParticleSet& share);

// A summary as bytes and back (what goes between ranks). decodeSummary throws
// std::runtime_error on bytes encodeSummary did not write.
std::string encodeSummary(const ShareSummary& s);
ShareSummary decodeSummary(std::string_view bytes);

// Finishes `set`, share `index` of the shares `all` summarises (in file order): the merged type
// table (named types merged by name in share order), the types' mean radii over every share,
// LoadOptions::radius, the type compaction of the whole timestep, its colour range, its count of
// skipped rows, and keys that are places in the whole timestep (file ids stay). Throws
// data::DataError when the shares' names exceed 256 types.
void finishShare(data::ParticleSet& set, const std::vector<ShareSummary>& all, std::size_t index, const data::LoadOptions& options,
                 const std::string& source);

// Where share `index`'s first kept particle stands among the whole timestep's kept ones.
std::uint64_t keptBefore(const std::vector<ShareSummary>& all, std::size_t index);

// ParticleSet::typicalRadius of the whole timestep averages the radii of its first 4096
// particles: a finished share writes its own into their slots (0 elsewhere), the shares' slots
// are summed (exact: one share writes each slot), and typicalRadiusOf averages them.
inline constexpr std::size_t kTypicalRadiusSlots = 4096;
void typicalRadiusSlots(const data::ParticleSet& set, std::uint64_t first, std::vector<float>& slots);
float typicalRadiusOf(const std::vector<float>& slots, std::uint64_t particles, const data::ParticleSet& any);

// The whole timestep's facts from every finished share's ParticleSet::wholeFacts (in any order).
data::WholeSetFacts mergeWholeFacts(const std::vector<data::WholeSetFacts>& parts, float typicalRadius);

} // namespace glyphcast::dist
