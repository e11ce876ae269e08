#include "renderer/dist/Partition.h"

#include <stdexcept>

namespace glyphcast::dist {

Partition::Partition(const protocol::Box3& bounds, int ranks) {
    if (ranks < 1) throw std::invalid_argument("a partition needs at least one rank");
    Node root;
    root.box = bounds;
    root.ranks = ranks;
    nodes_.push_back(root);
}

int Partition::leafOf(const glm::vec3& p) const {
    int n = 0;
    while (nodes_[static_cast<std::size_t>(n)].axis >= 0) {
        const Node& node = nodes_[static_cast<std::size_t>(n)];
        n = static_cast<double>(p[node.axis]) < node.cut ? node.left : node.right;
    }
    return n;
}

const protocol::Box3& Partition::boxOf(int rank) const {
    for (const Node& n : nodes_)
        if (n.axis < 0 && n.firstRank == rank && n.ranks == 1) return n.box;
    throw std::out_of_range("no region of rank " + std::to_string(rank));
}

bool Partition::finished() const {
    for (const Node& n : nodes_)
        if (n.axis < 0 && n.ranks > 1) return false;
    return true;
}

void Partition::cutNode(int n, int axis, double cut) {
    Node node = nodes_[static_cast<std::size_t>(n)];
    if (node.axis >= 0 || node.ranks < 2) throw std::logic_error("only a leaf of several ranks is cut");
    Node lower, upper;
    lower.box = upper.box = node.box;
    lower.box.hi[axis] = cut;
    upper.box.lo[axis] = cut;
    lower.firstRank = node.firstRank;
    lower.ranks = node.ranks / 2;
    upper.firstRank = node.firstRank + lower.ranks;
    upper.ranks = node.ranks - lower.ranks;
    node.axis = axis;
    node.cut = cut;
    node.left = static_cast<int>(nodes_.size());
    node.right = node.left + 1;
    nodes_[static_cast<std::size_t>(n)] = node;
    nodes_.push_back(lower);
    nodes_.push_back(upper);
}

std::vector<std::uint64_t> countBins(const Partition& partition, const std::vector<BinQuery>& queries, const std::vector<glm::vec3>& positions) {
    return countBinsOf(partition, queries, [&](auto&& f) {
        for (const glm::vec3& p : positions) f(p);
    });
}

namespace {

int longestAxis(const protocol::Box3& b) {
    const glm::dvec3 s = b.size();
    return s.x >= s.y && s.x >= s.z ? 0 : s.y >= s.z ? 1 : 2;
}

// The bin where the running count first reaches `target`: [bin, count below it).
std::pair<int, std::uint64_t> binReaching(const std::uint64_t* counts, int bins, std::uint64_t target) {
    std::uint64_t below = 0;
    for (int b = 0; b < bins; ++b) {
        if (below + counts[b] >= target) return {b, below};
        below += counts[b];
    }
    return {bins - 1, below - counts[bins - 1]};
}

} // namespace

Partition balancedPartition(const protocol::Box3& bounds, int ranks, const BinCounter& count, int bins) {
    Partition p(bounds, ranks);
    if (bins < 2) throw std::invalid_argument("a partition needs at least two bins");
    while (!p.finished()) {
        // Every leaf of several ranks, cut along its longest axis.
        std::vector<BinQuery> coarse;
        for (std::size_t n = 0; n < p.nodes().size(); ++n) {
            const Partition::Node& node = p.nodes()[n];
            if (node.axis >= 0 || node.ranks < 2) continue;
            BinQuery q;
            q.node = static_cast<int>(n);
            q.axis = longestAxis(node.box);
            q.lo = node.box.lo[q.axis];
            // Half open: the upper bound itself falls in the last bin.
            q.hi = std::nextafter(node.box.hi[q.axis], std::numeric_limits<double>::infinity());
            if (!(q.hi > q.lo)) q.hi = q.lo + 1.0;  // a flat or empty region: any cut will do
            q.bins = bins;
            coarse.push_back(q);
        }
        const std::vector<std::uint64_t> first = count(p, coarse);
        // The node's total and the lower side's share, then the bin that reaches it, refined.
        std::vector<BinQuery> fine;
        std::vector<std::uint64_t> targets;
        for (std::size_t q = 0; q < coarse.size(); ++q) {
            const std::uint64_t* c = first.data() + q * static_cast<std::size_t>(bins);
            std::uint64_t total = 0;
            for (int b = 0; b < bins; ++b) total += c[b];
            const Partition::Node& node = p.nodes()[static_cast<std::size_t>(coarse[q].node)];
            const auto lowerRanks = static_cast<std::uint64_t>(node.ranks / 2);
            // Rounded to nearest: the lower side's share of the particles.
            const std::uint64_t target = (total * lowerRanks * 2 + static_cast<std::uint64_t>(node.ranks)) / (2 * static_cast<std::uint64_t>(node.ranks));
            const auto [bin, below] = binReaching(c, bins, target);
            const double width = (coarse[q].hi - coarse[q].lo) / bins;
            BinQuery r = coarse[q];
            r.lo = coarse[q].lo + width * bin;
            r.hi = bin + 1 == bins ? coarse[q].hi : coarse[q].lo + width * (bin + 1);
            fine.push_back(r);
            targets.push_back(target - below);
        }
        const std::vector<std::uint64_t> second = count(p, fine);
        for (std::size_t q = 0; q < fine.size(); ++q) {
            const std::uint64_t* c = second.data() + q * static_cast<std::size_t>(bins);
            std::uint64_t inBin = 0;
            for (int b = 0; b < bins; ++b) inBin += c[b];
            double cut = fine[q].lo;
            if (targets[q] > 0 && inBin > 0) {
                // The cut after the fine bin that reaches the target: what lies below it goes low.
                const int bin = binReaching(c, bins, targets[q]).first;
                cut = fine[q].lo + (fine[q].hi - fine[q].lo) / bins * (bin + 1);
            }
            if (!(p.nodes()[static_cast<std::size_t>(fine[q].node)].box.size()[fine[q].axis] > 0)) cut = fine[q].lo;
            p.cutNode(fine[q].node, fine[q].axis, cut);
        }
    }
    return p;
}

} // namespace glyphcast::dist
