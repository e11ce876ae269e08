#include "renderer/dist/Shares.h"

#include "renderer/data/DataError.h"
#include "renderer/data/Elements.h"
#include "renderer/data/ParallelText.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace glyphcast::dist {
namespace {

// Bytes in, bytes out: fixed-size values as they lie in memory (every rank is the same build on
// the same kind of node), strings and vectors with their lengths first.
class Writer {
public:
    template <class T>
    void put(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        out.append(reinterpret_cast<const char*>(&v), sizeof v);
    }
    void put(const std::string& s) {
        put<std::uint64_t>(s.size());
        out.append(s);
    }
    template <class T>
    void put(const std::vector<T>& v) {
        put<std::uint64_t>(v.size());
        for (const T& e : v) put(e);
    }
    void put(const data::ParticleType& t) {
        put(t.name);
        put(t.radius);
        put(t.colour);
    }
    std::string out;
};

class Reader {
public:
    explicit Reader(std::string_view in) : in_(in) {}
    template <class T>
    void get(T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        need(sizeof v);
        std::memcpy(&v, in_.data() + at_, sizeof v);
        at_ += sizeof v;
    }
    void get(std::string& s) {
        std::uint64_t n = 0;
        get(n);
        need(n);
        s.assign(in_.data() + at_, n);
        at_ += n;
    }
    template <class T>
    void get(std::vector<T>& v) {
        std::uint64_t n = 0;
        get(n);
        if (n > in_.size()) throw std::runtime_error("a share's summary is cut short");
        v.resize(n);
        for (T& e : v) get(e);
    }
    void get(data::ParticleType& t) {
        get(t.name);
        get(t.radius);
        get(t.colour);
    }
    bool done() const { return at_ == in_.size(); }

private:
    void need(std::size_t n) const {
        if (n > in_.size() - at_) throw std::runtime_error("a share's summary is cut short");
    }
    std::string_view in_;
    std::size_t at_ = 0;
};

template <class IO, class S>
void fields(IO& io, S& s) {
    io.put(s.rows), io.put(s.kept), io.put(s.skipped);
    io.put(s.keysLost), io.put(s.keysAreIds), io.put(s.namedTypes), io.put(s.elementScale);
    io.put(s.names), io.put(s.types), io.put(s.radiusSum), io.put(s.radiusRows), io.put(s.used);
    io.put(s.hasAttribute), io.put(s.attributeMin), io.put(s.attributeMax);
}

// Reader with put() as get(), so that one list of fields serves both ways.
struct GetAll {
    Reader& r;
    template <class T>
    void put(T& v) {
        r.get(v);
    }
};

} // namespace

ShareSummary summarize(const data::ParticleSet& share) {
    if (!share.share) throw std::logic_error("summarize: the set is no share");
    const data::ShareFacts& f = *share.share;
    ShareSummary s;
    s.rows = f.rows;
    s.kept = share.size();
    s.skipped = share.skippedNonFinite;
    s.keysLost = f.keysLost;
    s.keysAreIds = share.keysAreIds;
    s.namedTypes = f.namedTypes;
    s.elementScale = f.elementScale;
    s.names = f.names;
    s.types = share.types;
    s.radiusSum = f.radiusSum;
    s.radiusRows = f.radiusRows;
    for (std::uint8_t t : share.typeIds) s.used[t] = 1;
    if (share.typeIds.empty() && share.size() > 0) s.used[0] = 1;
    if (share.attribute) {
        s.hasAttribute = true;
        s.attributeMin = share.attribute->min;
        s.attributeMax = share.attribute->max;
    }
    return s;
}

std::string encodeSummary(const ShareSummary& s) {
    Writer w;
    fields(w, s);
    return std::move(w.out);
}

ShareSummary decodeSummary(std::string_view bytes) {
    Reader r(bytes);
    GetAll g{r};
    ShareSummary s;
    fields(g, s);
    if (!r.done()) throw std::runtime_error("a share's summary has bytes past its end");
    return s;
}

std::uint64_t keptBefore(const std::vector<ShareSummary>& all, std::size_t index) {
    std::uint64_t n = 0;
    for (std::size_t k = 0; k < index && k < all.size(); ++k) n += all[k].kept;
    return n;
}

void finishShare(data::ParticleSet& set, const std::vector<ShareSummary>& all, std::size_t index, const data::LoadOptions& options,
                 const std::string& source) {
    if (index >= all.size()) throw std::logic_error("finishShare: no summary for this share");
    const ShareSummary& mine = all[index];
    const bool named = std::any_of(all.begin(), all.end(), [](const ShareSummary& s) { return s.namedTypes; });

    // The merged table, and each share's ids in it.
    std::vector<data::ParticleType> types;
    std::vector<std::array<std::uint8_t, 256>> remaps(all.size());
    for (auto& r : remaps)
        for (std::size_t t = 0; t < 256; ++t) r[t] = static_cast<std::uint8_t>(t);
    if (named) {
        // As one pass over the timestep numbers them: in order of first appearance.
        data::text::NameIndex merged;
        for (std::size_t k = 0; k < all.size(); ++k)
            for (std::size_t i = 0; i < all[k].names.size(); ++i)
                if (!merged.number(all[k].names[i], remaps[k][i])) throw data::DataError(source, "", "more than 256 distinct elements");
        for (std::size_t i = 0; i < merged.names().size(); ++i) types.push_back(data::typeForElementName(merged.names()[i], i, mine.elementScale));
        if (types.empty()) types = all.front().types;
    } else {
        std::size_t longest = 0;
        for (std::size_t k = 1; k < all.size(); ++k)
            if (all[k].types.size() > all[longest].types.size()) longest = k;
        types = all[longest].types;
    }

    // The types' radii: the means of their particles' own over every share, in share order.
    std::vector<double> sum(types.size(), 0.0);
    std::vector<std::uint64_t> rows(types.size(), 0);
    for (std::size_t k = 0; k < all.size(); ++k) {
        const ShareSummary& s = all[k];
        for (std::size_t t = 0; t < s.radiusRows.size() && t < s.radiusSum.size(); ++t) {
            if (named && t >= s.names.size()) continue;
            const std::size_t g = remaps[k][t];
            if (g >= types.size()) continue;
            sum[g] += s.radiusSum[t];
            rows[g] += s.radiusRows[t];
        }
    }
    for (std::size_t t = 0; t < types.size(); ++t)
        if (rows[t]) types[t].radius = static_cast<float>(sum[t] / static_cast<double>(rows[t]));
    if (options.radius)
        for (data::ParticleType& t : types) t.radius = *options.radius;

    // This share's ids, then the types any share uses.
    if (named)
        for (std::uint8_t& t : set.typeIds) t = remaps[index][t];
    std::array<std::uint8_t, 256> used{};
    for (std::size_t k = 0; k < all.size(); ++k)
        for (std::size_t t = 0; t < 256; ++t)
            if (all[k].used[t]) used[remaps[k][t]] = 1;
    set.types = std::move(types);
    // Ids beyond this share's own table were never written; a share holding one type with no
    // typeIds of its own (an untyped file) keeps none.
    set.compactTypes(used);

    // The colour range over every share.
    if (set.attribute) {
        float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
        for (const ShareSummary& s : all)
            if (s.hasAttribute) {
                lo = std::min(lo, s.attributeMin);
                hi = std::max(hi, s.attributeMax);
            }
        set.attribute->min = lo;
        set.attribute->max = hi;
        set.attribute->finishRange();
    }

    std::uint64_t skipped = 0, rowsBefore = 0;
    for (std::size_t k = 0; k < all.size(); ++k) {
        skipped += all[k].skipped;
        if (k < index) rowsBefore += all[k].rows;
    }
    set.skippedNonFinite = skipped;

    // Keys: file ids stay; places count from the timestep's first row; where any share lost
    // its ids, every share's keys are places among those kept (keepPlacesAsKeys of the whole).
    if (options.keepKeys) {
        const bool lost = std::any_of(all.begin(), all.end(), [](const ShareSummary& s) { return s.keysLost; });
        const bool ids = !lost && std::any_of(all.begin(), all.end(), [](const ShareSummary& s) { return s.keysAreIds; });
        if (lost) {
            const std::uint64_t first = keptBefore(all, index);
            set.keys.resize(set.size());
            for (std::size_t i = 0; i < set.keys.size(); ++i) set.keys[i] = static_cast<std::uint32_t>(first + i);
        } else if (!ids) {
            for (std::uint32_t& k : set.keys) k = static_cast<std::uint32_t>(k + rowsBefore);
        }
        set.keysAreIds = ids;
    }
    set.share.reset();
    set.checkInvariants();
}

void typicalRadiusSlots(const data::ParticleSet& set, std::uint64_t first, std::vector<float>& slots) {
    slots.assign(kTypicalRadiusSlots, 0.0f);
    for (std::uint64_t i = 0; first + i < kTypicalRadiusSlots && i < set.size(); ++i) slots[first + i] = set.radiusOf(i);
}

float typicalRadiusOf(const std::vector<float>& slots, std::uint64_t particles, const data::ParticleSet& any) {
    // As ParticleSet::typicalRadius of the whole set, summed in the same order.
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(particles, kTypicalRadiusSlots));
    if (n == 0) return any.types.empty() ? 1.0f : any.types[0].radius;
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) sum += slots[i];
    return static_cast<float>(sum / static_cast<double>(n));
}

data::WholeSetFacts mergeWholeFacts(const std::vector<data::WholeSetFacts>& parts, float typicalRadius) {
    data::WholeSetFacts w;
    for (const data::WholeSetFacts& p : parts) {
        w.localBounds.extend(p.localBounds);
        w.sphereBounds.extend(p.sphereBounds);
        w.particles += p.particles;
    }
    w.typicalRadius = typicalRadius;
    return w;
}

} // namespace glyphcast::dist
