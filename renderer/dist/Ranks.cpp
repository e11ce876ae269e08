#include "renderer/dist/Ranks.h"

#include "renderer/dist/Shares.h"

#include <algorithm>
#include <array>
#include <limits>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <string>
#include <vector>

namespace glyphcast::dist {

Ranks::Ranks(int& argc, char**& argv, int threads) {
    // Serialized at least: the server's render thread, not the one that starts MPI, makes its
    // calls; multiple where the server's load threads make theirs beside it (ShareLoads).
    int provided = 0;
    MPI_Init_thread(&argc, &argv, std::max(threads, static_cast<int>(MPI_THREAD_SERIALIZED)), &provided);
    if (provided < MPI_THREAD_SERIALIZED) {
        MPI_Finalize();
        throw std::runtime_error("this MPI cannot be called from a thread other than the one that started it (MPI_THREAD_SERIALIZED)");
    }
    threadLevel_ = provided;
    MPI_Comm_dup(MPI_COMM_WORLD, &comm_);
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
    MPI_Comm node = MPI_COMM_NULL;
    MPI_Comm_split_type(comm_, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
    MPI_Comm_rank(node, &localRank_);
    MPI_Comm_free(&node);
}

Ranks::~Ranks() {
    MPI_Comm_free(&comm_);
    MPI_Finalize();
}

namespace {
int asCountOf(std::uint64_t n) {
    if (n > static_cast<std::uint64_t>(std::numeric_limits<int>::max())) throw std::runtime_error("a message past 2 GB between ranks");
    return static_cast<int>(n);
}
} // namespace

void broadcastText(std::string& text, MPI_Comm comm) {
    std::uint64_t n = text.size();
    MPI_Bcast(&n, 1, MPI_UINT64_T, 0, comm);
    text.resize(n);
    MPI_Bcast(text.data(), asCountOf(n), MPI_CHAR, 0, comm);
}

BinCounter binCounter(const data::ParticleSet& set, MPI_Comm comm) {
    return [&set, comm](const Partition& p, const std::vector<BinQuery>& queries) {
        std::vector<std::uint64_t> counts = countBinsOf(p, queries, [&](auto&& f) { set.forEachPosition([&](std::size_t, const glm::vec3& pos) { f(pos); }); });
        MPI_Allreduce(MPI_IN_PLACE, counts.data(), static_cast<int>(counts.size()), MPI_UINT64_T, MPI_SUM, comm);
        return counts;
    };
}

namespace {

// One element of T as an MPI type: counts stay particle counts (int), not bytes.
template <class T>
struct ElementType {
    ElementType() {
        MPI_Type_contiguous(static_cast<int>(sizeof(T)), MPI_BYTE, &type);
        MPI_Type_commit(&type);
    }
    ~ElementType() { MPI_Type_free(&type); }
    ElementType(const ElementType&) = delete;
    ElementType& operator=(const ElementType&) = delete;
    MPI_Datatype type = MPI_DATATYPE_NULL;
};

int asCount(std::size_t n) {
    if (n > static_cast<std::size_t>(std::numeric_limits<int>::max())) throw std::runtime_error("more than 2^31 particles go between two ranks");
    return static_cast<int>(n);
}

// The particles of each destination, in order: `order` lists source indices grouped by rank.
struct Plan {
    std::vector<std::size_t> order;
    std::vector<int> sendCounts, sendOffsets, recvCounts, recvOffsets;
    std::size_t received = 0;
};

template <class Array>
void exchangeArray(Array& a, const Plan& plan, MPI_Comm comm) {
    using T = typename Array::value_type;
    std::vector<T> out(plan.order.size());
    for (std::size_t i = 0; i < plan.order.size(); ++i) out[i] = a[plan.order[i]];
    Array in;
    in.resize(plan.received);
    ElementType<T> type;
    MPI_Alltoallv(out.data(), plan.sendCounts.data(), plan.sendOffsets.data(), type.type, in.data(), plan.recvCounts.data(), plan.recvOffsets.data(), type.type,
                  comm);
    a = std::move(in);
}

} // namespace

void exchangeParticles(data::ParticleSet& set, const Partition& partition, MPI_Comm comm) {
    if (set.isQuantized()) throw std::runtime_error("the particle exchange moves float positions only");
    int size = 1;
    MPI_Comm_size(comm, &size);
    if (partition.ranks() != size) throw std::runtime_error("a partition of " + std::to_string(partition.ranks()) + " ranks on " + std::to_string(size));
    // Every rank must hold the same arrays (and types), or the exchange would mix shapes.
    const std::size_t n = set.size();
    const std::array<std::uint64_t, 7> shape{n == 0 ? 0u : 1u, !set.typeIds.empty(), !set.radii.empty(), !set.colours.empty(), !set.keys.empty(),
                                             set.attribute.has_value(), set.types.size()};
    std::array<std::uint64_t, 7> lo = shape, hi = shape;
    // Ranks without particles say nothing about their arrays.
    if (n == 0) {
        lo.fill(std::numeric_limits<std::uint64_t>::max());
        hi.fill(0);
    }
    MPI_Allreduce(MPI_IN_PLACE, lo.data(), 7, MPI_UINT64_T, MPI_MIN, comm);
    MPI_Allreduce(MPI_IN_PLACE, hi.data(), 7, MPI_UINT64_T, MPI_MAX, comm);
    for (std::size_t k = 1; k < 7; ++k)
        if (hi[0] && lo[k] != hi[k]) throw std::runtime_error("the ranks' shares hold different per-particle arrays or type tables");

    Plan plan;
    plan.sendCounts.assign(static_cast<std::size_t>(size), 0);
    std::vector<int> dest(n);
    set.forEachPosition([&](std::size_t i, const glm::vec3& p) {
        dest[i] = partition.rankOf(p);
        ++plan.sendCounts[static_cast<std::size_t>(dest[i])];
    });
    plan.sendOffsets.assign(static_cast<std::size_t>(size), 0);
    for (int r = 1; r < size; ++r) plan.sendOffsets[static_cast<std::size_t>(r)] = plan.sendOffsets[static_cast<std::size_t>(r - 1)] + plan.sendCounts[static_cast<std::size_t>(r - 1)];
    plan.order.resize(n);
    std::vector<int> next = plan.sendOffsets;
    for (std::size_t i = 0; i < n; ++i) plan.order[static_cast<std::size_t>(next[static_cast<std::size_t>(dest[i])]++)] = i;
    plan.recvCounts.assign(static_cast<std::size_t>(size), 0);
    MPI_Alltoall(plan.sendCounts.data(), 1, MPI_INT, plan.recvCounts.data(), 1, MPI_INT, comm);
    plan.recvOffsets.assign(static_cast<std::size_t>(size), 0);
    std::size_t received = 0;
    for (int r = 0; r < size; ++r) {
        plan.recvOffsets[static_cast<std::size_t>(r)] = asCount(received);
        received += static_cast<std::size_t>(plan.recvCounts[static_cast<std::size_t>(r)]);
    }
    asCount(received);
    plan.received = received;

    // Ranks that held nothing take the arrays the others hold.
    const bool any = hi[0] != 0;
    auto exchangeIf = [&](auto& array, std::size_t k) {
        if (any && hi[k]) exchangeArray(array, plan, comm);
    };
    exchangeArray(set.positions, plan, comm);
    exchangeIf(set.typeIds, 1);
    exchangeIf(set.radii, 2);
    exchangeIf(set.colours, 3);
    exchangeIf(set.keys, 4);
    if (any && hi[5]) {
        // The column's range is the whole set's: of every rank's share before the move.
        std::array<float, 2> range{std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity()};
        if (n > 0) range = {set.attribute->min, -set.attribute->max};
        MPI_Allreduce(MPI_IN_PLACE, range.data(), 2, MPI_FLOAT, MPI_MIN, comm);
        if (!set.attribute) set.attribute.emplace();
        exchangeArray(set.attribute->values, plan, comm);
        set.attribute->min = range[0];
        set.attribute->max = -range[1];
    }
    set.quantized = {};
}

protocol::Box3 reduceCentreBounds(const data::ParticleSet& set, MPI_Comm comm) {
    const protocol::Box3 b = set.localCentreBounds();
    std::array<double, 6> v{b.lo.x, b.lo.y, b.lo.z, -b.hi.x, -b.hi.y, -b.hi.z};
    MPI_Allreduce(MPI_IN_PLACE, v.data(), 6, MPI_DOUBLE, MPI_MIN, comm);
    return protocol::Box3{{v[0], v[1], v[2]}, {-v[3], -v[4], -v[5]}};
}

namespace {

// Every rank's bytes, in rank order (an all-gather of lengths, then of the bytes).
std::vector<std::string> allGatherBytes(const std::string& mine, MPI_Comm comm) {
    int size = 1;
    MPI_Comm_size(comm, &size);
    const int n = asCount(mine.size());
    std::vector<int> counts(static_cast<std::size_t>(size)), offsets(static_cast<std::size_t>(size), 0);
    MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
    std::size_t total = 0;
    for (int r = 0; r < size; ++r) {
        offsets[static_cast<std::size_t>(r)] = asCount(total);
        total += static_cast<std::size_t>(counts[static_cast<std::size_t>(r)]);
    }
    std::string all(asCount(total), '\0');
    MPI_Allgatherv(mine.data(), n, MPI_CHAR, all.data(), counts.data(), offsets.data(), MPI_CHAR, comm);
    std::vector<std::string> out;
    for (int r = 0; r < size; ++r)
        out.push_back(all.substr(static_cast<std::size_t>(offsets[static_cast<std::size_t>(r)]), static_cast<std::size_t>(counts[static_cast<std::size_t>(r)])));
    return out;
}

// A failure on any rank becomes the same DataError on every rank: the lowest failing rank's.
void agreeOnFailure(const std::optional<data::DataError>& error, MPI_Comm comm) {
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    int failing = error ? rank : size;
    MPI_Allreduce(MPI_IN_PLACE, &failing, 1, MPI_INT, MPI_MIN, comm);
    if (failing == size) return;
    std::string parts[3];
    if (rank == failing) parts[0] = error->source(), parts[1] = error->where(), parts[2] = error->reason();
    for (std::string& p : parts) {
        std::uint64_t n = p.size();
        MPI_Bcast(&n, 1, MPI_UINT64_T, failing, comm);
        p.resize(n);
        MPI_Bcast(p.data(), static_cast<int>(n), MPI_CHAR, failing, comm);
    }
    throw data::DataError(parts[0], parts[1], parts[2]);
}

} // namespace

data::ParticleSet loadShares(data::ParticleSource& source, std::size_t frame, const data::LoadOptions& options, MPI_Comm comm, bool* shared, bool allowShares) {
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    // The source is not touched after the first collective below (the server's other ranks may
    // close their data sets once rank 0 has its part).
    const std::string name = source.name();
    data::LoadOptions mine = options;
    if (allowShares) mine.share = data::LoadShare{static_cast<unsigned>(rank), static_cast<unsigned>(size)};
    data::ParticleSet set;
    std::optional<data::DataError> error;
    try {
        set = source.loadFrame(frame, mine);
    } catch (const data::DataError& e) {
        error = e;
    } catch (const std::exception& e) {
        error = data::DataError(name, "", e.what());
    }
    agreeOnFailure(error, comm);
    // Every rank read a share, or every rank read the timestep whole (one file, one reader).
    int shares[2] = {set.share ? 1 : 0, set.share ? 1 : 0};
    shares[1] = -shares[1];
    MPI_Allreduce(MPI_IN_PLACE, shares, 2, MPI_INT, MPI_MIN, comm);
    const bool allShared = shares[0] == 1, noneShared = shares[1] == 0;
    if (!allShared && !noneShared) throw std::runtime_error("some ranks read a share of the timestep and some read it whole");
    if (shared) *shared = allShared;
    if (noneShared) {
        // The whole timestep on every rank: its facts, then this rank's rows of it.
        set.whole = set.wholeFacts();
        if (options.keepKeys) data::keepPlacesAsKeys(set);
        const std::size_t total = set.size(), r = static_cast<std::size_t>(rank), n = static_cast<std::size_t>(size);
        const std::size_t first = total * r / n, last = total * (r + 1) / n;
        set.moveParticles(first, 0, last - first);
        set.truncateParticles(last - first);
        return set;
    }
    std::vector<ShareSummary> all;
    for (const std::string& bytes : allGatherBytes(encodeSummary(summarize(set)), comm)) all.push_back(decodeSummary(bytes));
    std::optional<data::DataError> mergeError;
    try {
        finishShare(set, all, static_cast<std::size_t>(rank), options, name);
    } catch (const data::DataError& e) {
        mergeError = e;  // the same on every rank: they merge the same summaries
    }
    agreeOnFailure(mergeError, comm);
    // The whole timestep's facts: bounds and counts of every share, the typical radius of its
    // first particles (each slot written by one rank, so the sum is exact).
    std::vector<float> slots;
    typicalRadiusSlots(set, keptBefore(all, static_cast<std::size_t>(rank)), slots);
    MPI_Allreduce(MPI_IN_PLACE, slots.data(), static_cast<int>(slots.size()), MPI_FLOAT, MPI_SUM, comm);
    std::vector<data::WholeSetFacts> parts(static_cast<std::size_t>(size));
    const data::WholeSetFacts own = set.wholeFacts();
    static_assert(std::is_trivially_copyable_v<data::WholeSetFacts>);
    MPI_Allgather(&own, sizeof own, MPI_BYTE, parts.data(), sizeof own, MPI_BYTE, comm);
    std::uint64_t particles = 0;
    for (const ShareSummary& s : all) particles += s.kept;
    const data::WholeSetFacts whole = mergeWholeFacts(parts, typicalRadiusOf(slots, particles, set));
    set.whole = whole;
    return set;
}

} // namespace glyphcast::dist
