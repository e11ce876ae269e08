#pragma once

#include "protocol/Box3.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <functional>
#include <vector>

namespace glyphcast::dist {

// The split of a data set's space among the ranks of a distributed run (docs/DISTRIBUTED.md):
// a k-d tree whose leaves are the ranks, each cut placed so that the two sides hold particle
// counts in proportion to their ranks (any rank count, not only powers of two). Each rank's part
// is then a box: compact, so its culling grid fits it and its glyphs occlude one another.
// Coordinates are the data set's own frame (relative to its origin), as the particles hold them.
class Partition {
public:
    struct Node {
        protocol::Box3 box;    // the region (the root's: the data's bounds)
        int firstRank = 0;     // the ranks [firstRank, firstRank + ranks) own it
        int ranks = 1;
        int axis = -1;         // -1: a leaf (one rank); else the cut's axis
        double cut = 0.0;      // positions with p[axis] < cut go to `left`, the rest to `right`
        int left = -1, right = -1;
    };

    // One region over `ranks` ranks, not cut yet.
    Partition(const protocol::Box3& bounds, int ranks);

    int ranks() const { return nodes_.front().ranks; }
    // The rank whose region holds p (positions outside the bounds go to the nearest side).
    int rankOf(const glm::vec3& p) const { return nodes_[static_cast<std::size_t>(leafOf(p))].firstRank; }
    int leafOf(const glm::vec3& p) const;
    // The region of rank r (once every node is a leaf of one rank).
    const protocol::Box3& boxOf(int rank) const;
    const std::vector<Node>& nodes() const { return nodes_; }
    bool finished() const;

    // Cuts node `n` (of more than one rank) at `cut` along `axis`: ranks/2 ranks to the lower side.
    void cutNode(int n, int axis, double cut);

private:
    std::vector<Node> nodes_;
};

// A question the partition asks of every rank's particles: how many fall in each of `bins`
// equal bins of [lo, hi) along `axis`, among those of node `node`.
struct BinQuery {
    int node = 0;
    int axis = 0;
    double lo = 0.0, hi = 0.0;
    int bins = 0;
};
// Answers queries for the particles of the whole run: counts in query order, `bins` of them a
// query. On one process it counts the given positions (countBins); on ranks it adds every rank's
// counts (an all-reduce).
using BinCounter = std::function<std::vector<std::uint64_t>(const Partition&, const std::vector<BinQuery>&)>;

// The counts of `positions` (a ParticleSet's, or any) for `queries` on `partition`.
std::vector<std::uint64_t> countBins(const Partition& partition, const std::vector<BinQuery>& queries, const std::vector<glm::vec3>& positions);
template <class ForEachPosition>
std::vector<std::uint64_t> countBinsOf(const Partition& partition, const std::vector<BinQuery>& queries, ForEachPosition&& forEach);

// Cuts `bounds` among `ranks` ranks, level by level: each node along its longest axis, at the
// place where the count below is the lower side's share, found with two rounds of `bins` bins
// (the second inside the first's bin): the sides are balanced to within one fine bin's count.
// Two calls of `count` a level, ceil(log2(ranks)) levels.
Partition balancedPartition(const protocol::Box3& bounds, int ranks, const BinCounter& count, int bins = 512);

// ---- template definition

template <class ForEachPosition>
std::vector<std::uint64_t> countBinsOf(const Partition& partition, const std::vector<BinQuery>& queries, ForEachPosition&& forEach) {
    std::vector<int> queryOfNode(partition.nodes().size(), -1);
    std::size_t total = 0;
    for (std::size_t q = 0; q < queries.size(); ++q) {
        queryOfNode[static_cast<std::size_t>(queries[q].node)] = static_cast<int>(q);
        total += static_cast<std::size_t>(queries[q].bins);
    }
    std::vector<std::size_t> firstBin(queries.size(), 0);
    for (std::size_t q = 1; q < queries.size(); ++q) firstBin[q] = firstBin[q - 1] + static_cast<std::size_t>(queries[q - 1].bins);
    std::vector<std::uint64_t> counts(total, 0);
    forEach([&](const glm::vec3& p) {
        const int q = queryOfNode[static_cast<std::size_t>(partition.leafOf(p))];
        if (q < 0) return;
        const BinQuery& b = queries[static_cast<std::size_t>(q)];
        const double v = static_cast<double>(p[b.axis]);
        if (!(v >= b.lo && v < b.hi)) return;  // outside the range asked about (a refinement's bin)
        const auto bin = std::min<std::size_t>(static_cast<std::size_t>((v - b.lo) / (b.hi - b.lo) * b.bins), static_cast<std::size_t>(b.bins - 1));
        ++counts[firstBin[static_cast<std::size_t>(q)] + bin];
    });
    return counts;
}

} // namespace glyphcast::dist
