#pragma once

#include "renderer/data/ParticleSource.h"
#include "renderer/dist/Partition.h"

#include <memory>
#include <mutex>
#include <optional>

namespace glyphcast::dist {

// One rank's view of a data source, for ranks that each read every timestep whole (the server
// on ranks, docs/DISTRIBUTED.md): each timestep as `inner` gives it, cut to this rank's region
// of a partition made from the first timestep loaded (the same on every rank: they all load the
// same first timestep), carrying the whole timestep's facts (data::WholeSetFacts, so the part is
// drawn with the whole set's projection) and keys that are places in the whole timestep (so a
// pick names the particle as one process would, and owners carry across timesteps). Regions
// stay fixed; a particle that moves across one changes rank. No MPI: any thread, like `inner`.
class RegionSource : public data::ParticleSource {
public:
    RegionSource(std::unique_ptr<data::ParticleSource> inner, int rank, int ranks);

    std::string name() const override { return inner_->name(); }
    std::string format() const override { return inner_->format(); }
    std::size_t frameCount() const override { return inner_->frameCount(); }
    std::vector<std::string> attributeNames() const override { return inner_->attributeNames(); }
    data::ParticleSet loadFrame(std::size_t frame, const data::LoadOptions& options) override;
    data::FrameLabel frameLabel(std::size_t frame) const override { return inner_->frameLabel(frame); }
    std::size_t refresh() override { return inner_->refresh(); }
    bool followable() const override { return inner_->followable(); }

    // The partition, once the first timestep made it.
    std::optional<Partition> partition() const;

private:
    std::unique_ptr<data::ParticleSource> inner_;
    int rank_, ranks_;
    mutable std::mutex mutex_;
    std::optional<Partition> partition_;
};

// Cuts `set` (whole) to rank `rank`'s region of `partition`, keeping its whole facts and, when
// `keys`, its places in the whole set as keys.
void keepRegion(data::ParticleSet& set, const Partition& partition, int rank, bool keys);

// The partition of a whole set over `ranks` ranks (balancedPartition over its own positions).
Partition partitionOf(const data::ParticleSet& set, int ranks);

} // namespace glyphcast::dist
