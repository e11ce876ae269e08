#include "renderer/dist/RegionSource.h"

namespace glyphcast::dist {

Partition partitionOf(const data::ParticleSet& set, int ranks) {
    return balancedPartition(set.localCentreBounds(), ranks, [&](const Partition& p, const std::vector<BinQuery>& queries) {
        return countBinsOf(p, queries, [&](auto&& f) { set.forEachPosition([&](std::size_t, const glm::vec3& pos) { f(pos); }); });
    });
}

void keepRegion(data::ParticleSet& set, const Partition& partition, int rank, bool keys) {
    if (!set.whole) set.whole = set.wholeFacts();
    if (keys) data::keepPlacesAsKeys(set);
    set.keepParticles([&](std::size_t, const glm::vec3& p) { return partition.rankOf(p) == rank; });
}

RegionSource::RegionSource(std::unique_ptr<data::ParticleSource> inner, int rank, int ranks) : inner_(std::move(inner)), rank_(rank), ranks_(ranks) {}

std::optional<Partition> RegionSource::partition() const {
    std::lock_guard lock(mutex_);
    return partition_;
}

data::ParticleSet RegionSource::loadFrame(std::size_t frame, const data::LoadOptions& options) {
    data::ParticleSet set = inner_->loadFrame(frame, options);
    std::optional<Partition> p;
    {
        std::lock_guard lock(mutex_);
        if (!partition_ && set.size() > 0) partition_ = partitionOf(set, ranks_);
        p = partition_;
    }
    if (p) keepRegion(set, *p, rank_, options.keepKeys);
    else set.whole = set.wholeFacts();
    return set;
}

} // namespace glyphcast::dist
