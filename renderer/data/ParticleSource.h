#pragma once

#include "renderer/data/DataError.h"
#include "renderer/data/ParticleSet.h"

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace glyphcast::data {

// Called with (bytes done, bytes total) while a large source (over 100 MB) is read.
using ProgressFn = std::function<void(std::uint64_t, std::uint64_t)>;
inline constexpr std::uint64_t kProgressThresholdBytes = 100ull << 20;

// One of `count` about equal parts of a timestep's rows, in file order: what one MPI rank reads
// (renderer/dist/Shares.h), so that no rank reads the whole timestep.
struct LoadShare {
    unsigned index = 0, count = 1;
};

// What the scene asks of a load: per-particle data is kept only when asked for and present.
struct LoadOptions {
    std::string colourBy;            // a scalar column to keep as the colour attribute; "" = by type
    bool perParticleRadius = true;   // keep per-particle radii when the source has them
    bool perParticleColour = true;   // keep per-particle colours when the source has them
    std::optional<float> radius;     // replaces every type's radius (and drops per-particle radii)
    unsigned threads = 0;            // text parsing threads (0: the machine's; small inputs use fewer)
    bool keepKeys = false;           // fill ParticleSet::keys (ids where the file has them)
    ProgressFn progress;
    std::uint64_t progressThresholdBytes = kProgressThresholdBytes;  // smaller inputs report nothing
    // Read only this share of the timestep's rows. A loader that can (uncompressed LAMMPS dumps
    // and XYZ files, MMPLD, and series of them) returns the share with ParticleSet::share set:
    // its type table, places, colour range and type compaction wait for every share's
    // (dist::finishShare). One that cannot ignores it and returns the whole timestep.
    std::optional<LoadShare> share;
};

// What a file says of one frame: the simulation's step number and its time, where it gives them.
struct FrameLabel {
    std::optional<std::uint64_t> step;
    std::optional<double> time;
};

// A data set of one or more frames (timesteps). Implementations index their input once when
// opened, so any frame loads on demand. loadFrame throws DataError on bad input; use the
// non-throwing loadFrame() below at trust boundaries.
//
// Threads: loadFrame may run on several threads at once (different frames or the same);
// refresh() and everything else must not run beside it (TimestepCache holds a shared lock for
// loads and an exclusive one for refresh).
class ParticleSource {
public:
    virtual ~ParticleSource() = default;
    virtual std::string name() const = 0;     // the file path or synthetic spec
    virtual std::string format() const = 0;   // "mmpld", "lammps", "xyz", "gro", "pdb", "synthetic"
    virtual std::size_t frameCount() const = 0;
    // Scalar per-particle columns that LoadOptions::colourBy may name.
    virtual std::vector<std::string> attributeNames() const { return {}; }
    virtual ParticleSet loadFrame(std::size_t frame, const LoadOptions& options) = 0;
    virtual FrameLabel frameLabel(std::size_t /*frame*/) const { return {}; }

    // Looks again at the input for frames appended since it was indexed (a simulation still
    // writing its dump): returns how many were added. A last frame still being written is not
    // counted until it is complete. Throws DataError when the input lost frames already indexed
    // (it shrank, or was rewritten); frameCount() is then unchanged and loads fail.
    virtual std::size_t refresh() { return 0; }
    // Whether the input can grow (refresh() can ever add frames).
    virtual bool followable() const { return false; }
};

// "path/to/file?frame=2&radius=0.5" or "synthetic:crack?n=1000000&seed=7". Parameters after
// '?' are `key=value` pairs joined by '&'. A path that exists as written (even with a '?')
// is taken whole.
struct DataSpec {
    std::string location;
    std::map<std::string, std::string> params;
};
DataSpec parseDataSpec(std::string_view text);

template <class T>
using DataResult = std::variant<T, DataError>;

// Opens a source by spec. Files are recognised by content (magic bytes, headers) before their
// extension; `format=NAME` forces a reader. Never throws: errors come back as DataError values.
DataResult<std::unique_ptr<ParticleSource>> openSource(std::string_view spec) noexcept;

// Loads one frame. Never throws.
DataResult<ParticleSet> loadFrame(ParticleSource& source, std::size_t frame, const LoadOptions& options) noexcept;

// The spec's frame=, radius= and colour= parameters (checked by openSource) applied where
// `options` and `frame` do not already say otherwise (explicit settings win).
void applySpecParams(const DataSpec& spec, LoadOptions& options, std::size_t& frame);

// The recognised formats of a file's first bytes and name, in the order they were tried; empty
// when nothing matches.
std::string detectFormat(std::string_view head, std::string_view path);

} // namespace glyphcast::data