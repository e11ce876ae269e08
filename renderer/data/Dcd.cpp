#include "renderer/data/Dcd.h"

#include "renderer/data/Elements.h"
#include "renderer/data/MappedFile.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>

namespace glyphcast::data::dcd {
namespace {

std::uint32_t swap32(std::uint32_t v) { return __builtin_bswap32(v); }
std::uint64_t swap64(std::uint64_t v) { return __builtin_bswap64(v); }

// What the header says of the frames that follow it.
struct Layout {
    bool swap = false;       // big-endian file on a little-endian host (or the other way)
    std::size_t marker = 4;  // bytes of each record's length markers
    std::uint32_t atoms = 0;
    bool cell = false, fourD = false;
    std::int64_t istart = 0, nsavc = 0;
    std::size_t firstFrame = 0, frameBytes = 0;
    glm::dvec3 cellLengths{0.0};  // from the first frame's unit cell record, if any
};

// Bounds-checked Fortran records over the map.
struct Records {
    const std::string& source;
    const char* base;
    std::size_t size;
    const Layout& layout;

    std::uint32_t u32(std::size_t at) const {
        std::uint32_t v;
        std::memcpy(&v, base + at, 4);
        return layout.swap ? swap32(v) : v;
    }
    float f32(std::size_t at) const {
        const std::uint32_t bits = u32(at);
        float f;
        std::memcpy(&f, &bits, 4);
        return f;
    }
    double f64(std::size_t at) const {
        std::uint64_t v;
        std::memcpy(&v, base + at, 8);
        if (layout.swap) v = swap64(v);
        double d;
        std::memcpy(&d, &v, 8);
        return d;
    }
    std::uint64_t markerAt(std::size_t at) const {
        if (layout.marker == 4) return u32(at);
        std::uint64_t v;
        std::memcpy(&v, base + at, 8);
        return layout.swap ? swap64(v) : v;
    }
    // The record at `pos` (its payload's offset; pos moves past it), which must be `expected`
    // bytes long when that is given.
    std::size_t record(std::size_t& pos, const char* what, std::optional<std::uint64_t> expected, std::uint64_t* length = nullptr) const {
        if (size - pos < layout.marker) fail(pos, std::string("file ends before ") + what);
        const std::uint64_t n = markerAt(pos);
        if (expected && n != *expected)
            fail(pos, std::string(what) + " record is " + std::to_string(n) + " bytes, expected " + std::to_string(*expected));
        if (size - pos - layout.marker < n || size - pos - layout.marker - n < layout.marker) fail(pos, std::string("file ends inside ") + what);
        const std::size_t payload = pos + layout.marker;
        if (markerAt(payload + n) != n) fail(payload + n, std::string(what) + " record's end marker does not match its start");
        pos = payload + n + layout.marker;
        if (length) *length = n;
        return payload;
    }
    [[noreturn]] void fail(std::size_t at, const std::string& why) const { throw DataError(source, "", "byte " + std::to_string(at) + ": " + why); }
};

Layout readHeader(const std::string& source, const char* base, std::size_t size) {
    Layout l;
    auto le32 = [&](std::size_t at) {
        std::uint32_t v = 0;
        if (size >= at + 4) std::memcpy(&v, base + at, 4);
        return v;
    };
    std::uint64_t first8 = 0;
    if (size >= 8) std::memcpy(&first8, base, 8);
    // 8-byte markers first: a little-endian one begins with the same 4 bytes as a 4-byte one.
    if (first8 == 84) l.swap = false, l.marker = 8;
    else if (swap64(first8) == 84) l.swap = true, l.marker = 8;
    else if (le32(0) == 84) l.swap = false, l.marker = 4;
    else if (swap32(le32(0)) == 84) l.swap = true, l.marker = 4;
    else throw DataError(source, "", "not a DCD file (its first record is not the 84-byte header)");
    const Records r{source, base, size, l};
    std::size_t pos = 0;
    const std::size_t head = r.record(pos, "the header", 84);
    if (std::memcmp(base + head, "CORD", 4) != 0) {
        if (std::memcmp(base + head, "VELD", 4) == 0) throw DataError(source, "", "a velocity DCD (VELD), not coordinates");
        throw DataError(source, "", "the header does not start with CORD");
    }
    auto icntrl = [&](int i) { return static_cast<std::int32_t>(r.u32(head + 4 + 4 * static_cast<std::size_t>(i))); };
    const bool charmm = icntrl(19) != 0;
    l.istart = icntrl(1);
    l.nsavc = icntrl(2);
    if (icntrl(8) > 0) throw DataError(source, "", "fixed atoms (NAMNF = " + std::to_string(icntrl(8)) + ") are not supported");
    l.cell = charmm && icntrl(10) != 0;
    l.fourD = charmm && icntrl(11) != 0;
    std::uint64_t titleBytes = 0;
    const std::size_t title = r.record(pos, "the title", std::nullopt, &titleBytes);
    if (titleBytes < 4) r.fail(title, "the title record is shorter than its count");
    const std::size_t natom = r.record(pos, "the atom count", 4);
    l.atoms = r.u32(natom);
    if (l.atoms == 0 || l.atoms > 0x7fffffffu) r.fail(natom, "atom count " + std::to_string(l.atoms) + " is not from 1 to 2^31 - 1");
    l.firstFrame = pos;
    const std::size_t coords = 2 * l.marker + 4 * static_cast<std::size_t>(l.atoms);
    l.frameBytes = (l.cell ? 2 * l.marker + 48 : 0) + 3 * coords + (l.fourD ? coords : 0);
    return l;
}

class DcdSource final : public ParticleSource {
public:
    DcdSource(const std::string& path, const std::string& topology) : file_(path) {
        layout_ = readHeader(path, file_.data(), file_.size());
        count();
        if (frames_ == 0) throw DataError(path, "", "no complete frame after the header (" + std::to_string(file_.size() - layout_.firstFrame) +
                                                        " bytes of the " + std::to_string(layout_.frameBytes) + " one takes)");
        if (!topology.empty()) loadTopology(topology);
        defaultRadius_ = touchingRadius();
    }

    std::string name() const override { return file_.path(); }
    std::string format() const override { return "dcd"; }
    std::size_t frameCount() const override { return frames_; }

    FrameLabel frameLabel(std::size_t frame) const override {
        FrameLabel label;
        if (layout_.nsavc > 0 && layout_.istart >= 0) label.step = static_cast<std::uint64_t>(layout_.istart) + frame * static_cast<std::uint64_t>(layout_.nsavc);
        return label;
    }

    ParticleSet loadFrame(std::size_t frame, const LoadOptions& options) override {
        if (frame >= frames_) throw DataError(name(), "", "frame " + std::to_string(frame) + " does not exist (the file has " + std::to_string(frames_) + ")");
        if (broken_) throw *broken_;
        if (!options.colourBy.empty()) throw DataError(name(), "", "cannot colour by \"" + options.colourBy + "\": a DCD holds positions only");
        file_.requireIntact();
        const std::size_t n = layout_.atoms;
        const Records r = records();
        std::size_t pos = layout_.firstFrame + frame * layout_.frameBytes;
        if (layout_.cell) r.record(pos, "the unit cell", 48);
        const std::size_t x = r.record(pos, "X", 4ull * n), y = r.record(pos, "Y", 4ull * n), z = r.record(pos, "Z", 4ull * n);
        auto coord = [&](std::size_t axis, std::size_t i) { return static_cast<double>(r.f32((axis == 0 ? x : axis == 1 ? y : z) + 4 * i)); };

        ParticleSet set;
        // Far from (0, 0, 0) (beyond 1e3) the first finite atom's rounded position is the origin.
        for (std::size_t i = 0; i < n; ++i) {
            const glm::dvec3 p(coord(0, i), coord(1, i), coord(2, i));
            if (!fitsFloat(p)) continue;
            if (std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) > 1e3) set.origin = glm::round(p);
            break;
        }
        const bool typed = topology_ && topology_->types.size() > 1;
        const bool radii = topology_ && !topology_->radii.empty() && options.perParticleRadius && !options.radius;
        set.positions.resize(n);
        if (typed) set.typeIds.resize(n);
        if (radii) set.radii.resize(n);
        if (options.keepKeys) set.keys.resize(n);
        std::size_t kept = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const glm::dvec3 p(coord(0, i), coord(1, i), coord(2, i));
            if (!fitsFloat(p)) {
                ++set.skippedNonFinite;
                continue;
            }
            set.positions[kept] = glm::vec3(p - set.origin);
            if (typed) set.typeIds[kept] = topology_->typeIds[i];
            if (radii) set.radii[kept] = topology_->radii[i];
            if (options.keepKeys) set.keys[kept] = static_cast<std::uint32_t>(i);
            ++kept;
        }
        set.truncateParticles(kept);
        if (topology_) set.types = topology_->types;
        else set.types = {ParticleType{"atom", defaultRadius_, categoricalColour(0)}};
        if (options.radius)
            for (ParticleType& t : set.types) t.radius = *options.radius;
        set.compactTypes();
        set.checkInvariants();
        return set;
    }

    bool followable() const override { return true; }

    std::size_t refresh() override {
        if (broken_) throw *broken_;
        const std::size_t indexedEnd = layout_.firstFrame + frames_ * layout_.frameBytes;
        const std::size_t at = fingerprintFrom(indexedEnd);
        try {
            if (!file_.grow()) return 0;
            if (file_.hash(at, indexedEnd - at) != fingerprint_)
                throw DataError(name(), "", "the file was rewritten since it was read (its first " + std::to_string(indexedEnd) + " bytes changed); open the data set again");
        } catch (const DataError& e) {
            broken_ = e;
            throw;
        }
        const std::size_t before = frames_;
        count();
        return frames_ - before;
    }

private:
    static constexpr std::size_t kFingerprintBytes = 4096;

    struct Topology {
        std::vector<ParticleType> types;
        std::vector<std::uint8_t> typeIds;  // per atom, in file order
        std::vector<float> radii;           // per atom, where the topology has them
    };

    Records records() const { return Records{file_.path(), file_.data(), file_.size(), layout_}; }

    // Complete frames from the file's size: a frame still being written waits.
    void count() {
        frames_ = file_.size() > layout_.firstFrame ? (file_.size() - layout_.firstFrame) / layout_.frameBytes : 0;
        const std::size_t indexedEnd = layout_.firstFrame + frames_ * layout_.frameBytes;
        const std::size_t at = fingerprintFrom(indexedEnd);
        fingerprint_ = file_.hash(at, indexedEnd - at);
    }

    // The last 4 KiB of frames read, never the header: NAMD and LAMMPS rewrite its frame count
    // as they write.
    std::size_t fingerprintFrom(std::size_t indexedEnd) const {
        return std::max(layout_.firstFrame, indexedEnd > kFingerprintBytes ? indexedEnd - kFingerprintBytes : 0);
    }

    void loadTopology(const std::string& spec) {
        // A relative topology sits beside the trajectory, as simulations write them.
        std::string resolved = spec;
        const std::filesystem::path beside = std::filesystem::path(file_.path()).parent_path() / spec;
        std::error_code ec;
        if (std::filesystem::path(spec).is_relative() && std::filesystem::exists(beside, ec)) resolved = beside.string();
        auto opened = openSource(resolved);
        if (auto* e = std::get_if<DataError>(&opened)) throw DataError(name(), "", "topology: " + std::string(e->what()));
        auto& src = *std::get<std::unique_ptr<ParticleSource>>(opened);
        auto loaded = data::loadFrame(src, 0, LoadOptions{});
        if (auto* e = std::get_if<DataError>(&loaded)) throw DataError(name(), "", "topology: " + std::string(e->what()));
        const ParticleSet& t = std::get<ParticleSet>(loaded);
        if (t.size() + t.skippedNonFinite != layout_.atoms || t.skippedNonFinite > 0)
            throw DataError(name(), "", "the topology " + resolved + " has " + std::to_string(t.size() + t.skippedNonFinite) + " atoms" +
                                            (t.skippedNonFinite ? " (" + std::to_string(t.skippedNonFinite) + " without finite positions)" : std::string()) +
                                            ", the DCD " + std::to_string(layout_.atoms));
        Topology top;
        top.types = t.types;
        top.typeIds.resize(t.size());
        for (std::size_t i = 0; i < t.size(); ++i) top.typeIds[i] = static_cast<std::uint8_t>(t.typeOf(i));
        if (!t.radii.empty()) top.radii.assign(t.radii.begin(), t.radii.end());
        topology_ = std::move(top);
    }

    // 0.56 (V/N)^(1/3): the touching radius of an fcc crystal of the first frame's density, V
    // from its unit cell where it has one (A, B and C lengths), else its bounds.
    float touchingRadius() const {
        const Records r = records();
        std::size_t pos = layout_.firstFrame;
        double volume = 0;
        if (layout_.cell) {
            const std::size_t c = r.record(pos, "the unit cell", 48);
            const double a = r.f64(c), b = r.f64(c + 16), cc = r.f64(c + 40);  // CHARMM order: A, gamma, B, beta, alpha, C
            if (a > 0 && b > 0 && cc > 0 && std::isfinite(a * b * cc)) volume = a * b * cc;
        }
        if (volume <= 0) {
            glm::dvec3 lo(std::numeric_limits<double>::max()), hi(std::numeric_limits<double>::lowest());
            const std::size_t n = layout_.atoms;
            const std::size_t x = r.record(pos, "X", 4ull * n), y = r.record(pos, "Y", 4ull * n), z = r.record(pos, "Z", 4ull * n);
            for (std::size_t i = 0; i < n; ++i) {
                const glm::dvec3 p(r.f32(x + 4 * i), r.f32(y + 4 * i), r.f32(z + 4 * i));
                if (!fitsFloat(p)) continue;
                lo = glm::min(lo, p);
                hi = glm::max(hi, p);
            }
            const glm::dvec3 len = hi - lo;
            if (len.x > 0 && len.y > 0 && len.z > 0) volume = len.x * len.y * len.z;
        }
        return volume > 0 ? static_cast<float>(0.56 * std::cbrt(volume / layout_.atoms)) : 0.5f;
    }

    MappedFile file_;
    Layout layout_;
    std::size_t frames_ = 0;
    std::uint64_t fingerprint_ = 0;
    std::optional<Topology> topology_;
    float defaultRadius_ = 0.5f;
    std::optional<DataError> broken_;
};

} // namespace

std::unique_ptr<ParticleSource> open(const std::string& path, const std::string& topology) { return std::make_unique<DcdSource>(path, topology); }

bool looksLike(std::string_view head) {
    auto at = [&](std::size_t offset) { return head.size() >= offset + 4 && std::memcmp(head.data() + offset, "CORD", 4) == 0; };
    std::uint32_t m4 = 0;
    std::uint64_t m8 = 0;
    if (head.size() >= 8) {
        std::memcpy(&m4, head.data(), 4);
        std::memcpy(&m8, head.data(), 8);
    }
    return ((m4 == 84 || swap32(m4) == 84) && at(4)) || ((m8 == 84 || swap64(m8) == 84) && at(8));
}

} // namespace glyphcast::data::dcd
