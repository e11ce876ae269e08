// The split of space among ranks (renderer/dist/Partition) and the depth IceT composites by
// (renderer/dist/DepthMap): MPI-free, on one process.

#include "renderer/data/Synthetic.h"
#include "renderer/dist/DepthMap.h"
#include "renderer/dist/Partition.h"
#include "renderer/dist/RegionSource.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace glyphcast::dist {
namespace {

protocol::Box3 boundsOf(const std::vector<glm::vec3>& points) {
    protocol::Box3 b;
    for (const glm::vec3& p : points) b.extend(glm::dvec3(p));
    return b;
}

std::vector<std::size_t> countsPerRank(const Partition& p, const std::vector<glm::vec3>& points) {
    std::vector<std::size_t> counts(static_cast<std::size_t>(p.ranks()), 0);
    for (const glm::vec3& q : points) ++counts[static_cast<std::size_t>(p.rankOf(q))];
    return counts;
}

Partition split(const std::vector<glm::vec3>& points, int ranks) {
    return balancedPartition(boundsOf(points), ranks, [&](const Partition& p, const std::vector<BinQuery>& q) { return countBins(p, q, points); });
}

TEST(Partition, EveryRankGetsItsShareOfAClusteredSetWithinOnePercent) {
    // Half the points in a tight cluster: equal-width cuts would be far off.
    std::mt19937 rng(7);
    std::normal_distribution<float> tight(0.0f, 0.5f);
    std::uniform_real_distribution<float> wide(-100.0f, 100.0f);
    std::vector<glm::vec3> points;
    for (int i = 0; i < 30000; ++i) points.emplace_back(tight(rng) + 20.0f, tight(rng), tight(rng));
    for (int i = 0; i < 30000; ++i) points.emplace_back(wide(rng), wide(rng) * 0.3f, wide(rng) * 0.2f);
    for (int ranks : {1, 2, 3, 4, 5, 8}) {
        const Partition p = split(points, ranks);
        ASSERT_TRUE(p.finished());
        const std::vector<std::size_t> counts = countsPerRank(p, points);
        const double share = static_cast<double>(points.size()) / ranks;
        for (int r = 0; r < ranks; ++r) EXPECT_NEAR(static_cast<double>(counts[static_cast<std::size_t>(r)]), share, 0.01 * share) << ranks << " ranks, rank " << r;
    }
}

TEST(Partition, RegionsTileTheBoundsAndHoldTheirOwnPoints) {
    data::SyntheticParams params;
    params.count = 20000;
    const data::ParticleSet set = data::generateSynthetic(params);
    std::vector<glm::vec3> points(set.positions.begin(), set.positions.end());
    const Partition p = split(points, 3);
    const protocol::Box3 all = boundsOf(points);
    double volume = 0;
    for (int r = 0; r < 3; ++r) {
        const protocol::Box3& b = p.boxOf(r);
        const glm::dvec3 s = b.size();
        volume += s.x * s.y * s.z;
    }
    const glm::dvec3 s = all.size();
    EXPECT_NEAR(volume, s.x * s.y * s.z, 1e-9 * s.x * s.y * s.z);  // disjoint and covering
    for (const glm::vec3& q : points) EXPECT_TRUE(p.boxOf(p.rankOf(q)).contains(glm::dvec3(q)));
    // The first cut is across the longest side.
    const Partition::Node& root = p.nodes().front();
    EXPECT_EQ(root.axis, s.x >= s.y && s.x >= s.z ? 0 : s.y >= s.z ? 1 : 2);
}

TEST(Partition, DegenerateSetsStillSplit) {
    // Every point the same: one rank gets them all, the others nothing, and nothing throws.
    const std::vector<glm::vec3> same(100, glm::vec3(1.0f, 2.0f, 3.0f));
    const Partition p = split(same, 4);
    EXPECT_TRUE(p.finished());
    std::size_t total = 0;
    for (std::size_t c : countsPerRank(p, same)) total += c;
    EXPECT_EQ(total, same.size());
    const Partition empty = split({}, 2);
    EXPECT_TRUE(empty.finished());
    EXPECT_THROW(Partition(protocol::Box3{}, 0), std::invalid_argument);
}

TEST(RegionSource, RanksTogetherHoldEveryParticleOnceWithTheWholeSetsFacts) {
    const std::string spec = "synthetic:ablation?n=30000";
    data::LoadOptions options;
    options.keepKeys = true;
    auto openWhole = data::openSource(spec);
    ASSERT_TRUE(std::holds_alternative<std::unique_ptr<data::ParticleSource>>(openWhole));
    const data::ParticleSet whole = std::get<std::unique_ptr<data::ParticleSource>>(openWhole)->loadFrame(0, options);
    const data::WholeSetFacts facts = whole.wholeFacts();
    std::vector<int> seen(whole.size(), 0);
    for (int rank = 0; rank < 3; ++rank) {
        auto opened = data::openSource(spec);
        RegionSource part(std::move(std::get<std::unique_ptr<data::ParticleSource>>(opened)), rank, 3);
        const data::ParticleSet set = part.loadFrame(0, options);
        ASSERT_TRUE(set.whole);
        EXPECT_EQ(set.whole->particles, whole.size());
        EXPECT_EQ(set.whole->localBounds.lo, facts.localBounds.lo);
        EXPECT_EQ(set.whole->localBounds.hi, facts.localBounds.hi);
        EXPECT_EQ(set.whole->typicalRadius, facts.typicalRadius);
        EXPECT_EQ(set.origin, whole.origin);
        EXPECT_NEAR(static_cast<double>(set.size()), whole.size() / 3.0, 0.01 * whole.size());
        ASSERT_EQ(set.keys.size(), set.size());
        for (std::size_t i = 0; i < set.size(); ++i) {
            const std::uint32_t k = set.keys[i];
            ASSERT_LT(k, whole.size());
            ++seen[k];
            EXPECT_EQ(set.positions[i], whole.positions[k]);  // the key is its place in the whole timestep
            EXPECT_EQ(set.typeOf(i), whole.typeOf(k));
        }
        ASSERT_TRUE(part.partition());
        for (std::size_t i = 0; i < set.size(); ++i) EXPECT_EQ(part.partition()->rankOf(set.positions[i]), rank);
    }
    for (int n : seen) ASSERT_EQ(n, 1);
}

TEST(DepthMap, KeepsEveryDepthDistinctInReverseOrderAndNeverReachesTheBackground) {
    // IceT keeps the smaller depth and takes 1.0 as the background; glyphcast's depth is
    // near / distance. Through the near/far 1e7 hard case and beyond, order is reversed exactly.
    std::vector<float> depths{1.0f, 0.999999f, 0.5f, 1e-3f, 1e-7f, 1e-8f, 1e-20f, 1e-37f, std::nextafter(1e-7f, 0.0f)};
    for (float d : depths) {
        const float t = toIceTDepth(d);
        EXPECT_LT(t, 1.0f) << d;
        EXPECT_GE(t, 0.0f) << d;
        EXPECT_TRUE(std::isnormal(t)) << d;
        EXPECT_EQ(fromIceTDepth(t), d) << d;
    }
    for (std::size_t i = 0; i < depths.size(); ++i)
        for (std::size_t j = 0; j < depths.size(); ++j)
            if (depths[i] > depths[j]) { EXPECT_LT(toIceTDepth(depths[i]), toIceTDepth(depths[j])) << depths[i] << " " << depths[j]; }
    // Adjacent floats stay adjacent: 1 - d would merge them.
    const float far = 3e-8f;
    EXPECT_NE(toIceTDepth(far), toIceTDepth(std::nextafter(far, 1.0f)));
    EXPECT_EQ(toIceTDepth(0.0f), 1.0f);
    EXPECT_EQ(toIceTDepth(-0.0f), 1.0f);
    EXPECT_EQ(toIceTDepth(std::nanf("")), 1.0f);
    EXPECT_EQ(fromIceTDepth(1.0f), 0.0f);
}

} // namespace
} // namespace glyphcast::dist
