#include "renderer/data/H5md.h"

#include "renderer/data/FrameAssembly.h"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>

namespace glyphcast::data::h5md {
namespace {

// A position frame may take at most this many times the file's bytes: a header that claims
// 10^9 atoms in a 1 KB file is a lie (compression of real positions gains under 2x).
constexpr std::uint64_t kMaxExpansion = 1000;

// An HDF5 identifier closed with its owner.
class Id {
public:
    Id() = default;
    Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
    Id(Id&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
    Id& operator=(Id&& o) noexcept {
        std::swap(id_, o.id_);
        std::swap(close_, o.close_);
        return *this;
    }
    Id(const Id&) = delete;
    Id& operator=(const Id&) = delete;
    ~Id() {
        if (id_ >= 0 && close_) close_(id_);
    }
    hid_t get() const { return id_; }
    explicit operator bool() const { return id_ >= 0; }

private:
    hid_t id_ = -1;
    herr_t (*close_)(hid_t) = nullptr;
};

// HDF5 prints its error stack to stderr by default; the loader says what failed instead. The
// setting is per thread in the thread-safe build Debian ships.
void quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// Whether `path` (relative to `loc`) names an object; false where any link on the way is
// missing (H5Lexists fails on a missing parent).
bool has(hid_t loc, const std::string& path) {
    std::size_t at = 0;
    while (at <= path.size()) {
        const std::size_t slash = path.find('/', at);
        const std::string prefix = path.substr(0, slash);
        if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
        if (slash == std::string::npos) break;
        at = slash + 1;
    }
    return H5Oexists_by_name(loc, path.c_str(), H5P_DEFAULT) > 0;
}

Id openObject(hid_t loc, const std::string& path) { return Id(H5Oopen(loc, path.c_str(), H5P_DEFAULT), H5Oclose); }

bool isGroup(hid_t loc, const std::string& path) {
    if (!has(loc, path)) return false;
    const Id o = openObject(loc, path);
    return o && H5Iget_type(o.get()) == H5I_GROUP;
}
bool isDataset(hid_t loc, const std::string& path) {
    if (!has(loc, path)) return false;
    const Id o = openObject(loc, path);
    return o && H5Iget_type(o.get()) == H5I_DATASET;
}

// A numeric dataset's shape, and reads of it.
struct Dataset {
    Id id;
    std::vector<hsize_t> dims;
    std::string path;

    bool numeric() const {
        const Id type(H5Dget_type(id.get()), H5Tclose);
        const H5T_class_t c = H5Tget_class(type.get());
        return c == H5T_INTEGER || c == H5T_FLOAT;
    }
    // Elements [start, start + count) of each dimension into `out` as `memType`.
    bool read(const std::vector<hsize_t>& start, const std::vector<hsize_t>& count, hid_t memType, void* out) const {
        const Id space(H5Dget_space(id.get()), H5Sclose);
        if (!space || H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) < 0) return false;
        const Id mem(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr), H5Sclose);
        return mem && H5Dread(id.get(), memType, mem.get(), space.get(), H5P_DEFAULT, out) >= 0;
    }
};

std::optional<Dataset> openDataset(hid_t loc, const std::string& path) {
    if (!isDataset(loc, path)) return std::nullopt;
    Dataset d;
    d.path = path;
    d.id = Id(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.id) return std::nullopt;
    const Id space(H5Dget_space(d.id.get()), H5Sclose);
    const int rank = space ? H5Sget_simple_extent_ndims(space.get()) : -1;
    if (rank < 0 || rank > 8) return std::nullopt;
    d.dims.resize(static_cast<std::size_t>(rank));
    if (rank > 0) H5Sget_simple_extent_dims(space.get(), d.dims.data(), nullptr);
    return d;
}

// An H5MD element: a dataset fixed in time, or a time series group {step, time, value} whose
// value has the frames as its first dimension.
struct Element {
    Dataset value;
    bool timeDependent = false;
    std::optional<Dataset> step, time;
};

std::optional<Element> openElement(hid_t group, const std::string& name) {
    Element e;
    if (isGroup(group, name)) {
        auto v = openDataset(group, name + "/value");
        if (!v) return std::nullopt;
        e.value = std::move(*v);
        e.timeDependent = true;
        e.step = openDataset(group, name + "/step");
        e.time = openDataset(group, name + "/time");
    } else {
        auto v = openDataset(group, name);
        if (!v) return std::nullopt;
        e.value = std::move(*v);
    }
    return e;
}

// A step or time series entry for frame i: explicit [frames] or a fixed interval (a scalar,
// with an `offset` attribute where it does not start at 0).
template <class T>
std::optional<T> seriesAt(const std::optional<Dataset>& d, std::size_t frame, hid_t memType) {
    if (!d) return std::nullopt;
    T v{};
    if (d->dims.size() == 1) {
        if (frame >= d->dims[0] || !d->read({frame}, {1}, memType, &v)) return std::nullopt;
        return v;
    }
    if (!d->dims.empty()) return std::nullopt;
    if (H5Dread(d->id.get(), memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v) < 0) return std::nullopt;
    T offset{};
    if (H5Aexists(d->id.get(), "offset") > 0) {
        const Id a(H5Aopen(d->id.get(), "offset", H5P_DEFAULT), H5Aclose);
        if (!a || H5Aread(a.get(), memType, &offset) < 0) offset = T{};
    }
    return static_cast<T>(offset + v * static_cast<T>(frame));
}

class H5mdSource final : public ParticleSource {
public:
    H5mdSource(const std::string& path, const std::string& group) : path_(path) {
        quiet();
        std::error_code ec;
        fileBytes_ = std::filesystem::file_size(path, ec);
        file_ = Id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
        if (!file_) fail("cannot open as HDF5 (damaged, cut short, or not HDF5)");
        if (!isGroup(file_.get(), "h5md")) fail("no /h5md group: an HDF5 file, but not H5MD");
        group_ = group.empty() ? findGroup() : group;
        if (group_.empty()) fail("no group under /particles has a position element");
        const std::string base = "particles/" + group_;
        if (!isGroup(file_.get(), base)) fail("no particle group /" + base);
        particles_ = Id(H5Gopen2(file_.get(), base.c_str(), H5P_DEFAULT), H5Gclose);
        auto pos = openElement(particles_.get(), "position");
        if (!pos) fail("/" + base + " has no position element");
        position_ = std::move(*pos);
        const std::vector<hsize_t>& d = position_.value.dims;
        const std::size_t rank = position_.timeDependent ? 3 : 2;
        if (d.size() != rank || d[rank - 1] != 3)
            fail("position/value is " + shape(d) + ", expected " + (position_.timeDependent ? "[frames][N][3]" : "[N][3]"));
        if (!position_.value.numeric()) fail("position holds no numbers");
        frames_ = position_.timeDependent ? static_cast<std::size_t>(d[0]) : 1;
        atoms_ = d[rank - 2];
        if (atoms_ > 0x7fffffffull) fail("position claims " + std::to_string(atoms_) + " particles (at most 2^31 - 1)");
        if (atoms_ * 12 > kMaxExpansion * std::max<std::uint64_t>(fileBytes_, 1024))
            fail("position claims " + std::to_string(atoms_) + " particles, more than a file of " + std::to_string(fileBytes_) + " bytes can hold");
        if (frames_ == 0) fail("position has no frames");
        species_ = perParticle("species");
        id_ = perParticle("id");
        discoverScalars();
        defaultRadius_ = touchingRadius();
    }

    std::string name() const override { return path_; }
    std::string format() const override { return "h5md"; }
    std::size_t frameCount() const override { return frames_; }
    std::vector<std::string> attributeNames() const override {
        std::vector<std::string> names;
        for (const auto& [n, e] : scalars_) names.push_back(n);
        return names;
    }

    FrameLabel frameLabel(std::size_t frame) const override {
        FrameLabel label;
        if (frame >= frames_) return label;
        quiet();
        if (auto s = seriesAt<std::int64_t>(position_.step, frame, H5T_NATIVE_INT64); s && *s >= 0) label.step = static_cast<std::uint64_t>(*s);
        if (auto t = seriesAt<double>(position_.time, frame, H5T_NATIVE_DOUBLE); t && std::isfinite(*t)) label.time = *t;
        return label;
    }

    ParticleSet loadFrame(std::size_t frame, const LoadOptions& options) override {
        if (frame >= frames_) throw DataError(path_, "", "frame " + std::to_string(frame) + " does not exist (the file has " + std::to_string(frames_) + ")");
        quiet();
        const std::size_t n = static_cast<std::size_t>(atoms_);
        const Element* colour = nullptr;
        if (!options.colourBy.empty()) {
            auto it = scalars_.find(options.colourBy);
            if (it == scalars_.end()) throw DataError(path_, "", "cannot colour by \"" + options.colourBy + "\": no such scalar element in /particles/" + group_);
            colour = &it->second;
        }
        std::vector<double> xyz(n * 3);
        if (!readPerParticle(position_, frame, 3, H5T_NATIVE_DOUBLE, xyz.data())) fail("cannot read position of frame " + std::to_string(frame));
        std::vector<long long> species, ids;
        if (species_) {
            species.resize(n);
            if (!readPerParticle(*species_, frame, 1, H5T_NATIVE_LLONG, species.data())) fail("cannot read species of frame " + std::to_string(frame));
        }
        if (id_ && options.keepKeys) {
            ids.resize(n);
            if (!readPerParticle(*id_, frame, 1, H5T_NATIVE_LLONG, ids.data())) fail("cannot read id of frame " + std::to_string(frame));
        }
        std::vector<float> values;
        if (colour) {
            values.resize(n);
            if (!readPerParticle(*colour, frame, 1, H5T_NATIVE_FLOAT, values.data())) fail("cannot read " + options.colourBy + " of frame " + std::to_string(frame));
        }

        // Species: LAMMPS-style 1..256 are types 1..256; 0..255 are species 0..255.
        bool oneBased = true;
        for (long long s : species) {
            if (s < 0 || s > 256) fail("species " + std::to_string(s) + " is outside 0..256");
            oneBased = oneBased && s >= 1;
        }
        for (long long s : species)
            if (!oneBased && s > 255) fail("species run from 0 to 256: more than 256 types");

        if (oneBased)
            for (long long& t : species) --t;
        AtomColumns c;
        c.atoms = n;
        c.xyz = xyz.data();
        c.types = species.empty() ? nullptr : species.data();
        c.ids = ids.empty() ? nullptr : ids.data();
        c.keepKeys = options.keepKeys;
        c.values = colour ? values.data() : nullptr;
        c.valueName = options.colourBy;
        AssembledFrame frameSet = assembleFrame(c);
        finishTypedFrame(frameSet.set, frameSet.typeCount, oneBased, oneBased ? "type" : "species", defaultRadius_, options.radius);
        return std::move(frameSet.set);
    }

private:
    [[noreturn]] void fail(const std::string& why) const { throw DataError(path_, "", why); }

    static std::string shape(const std::vector<hsize_t>& d) {
        std::string s;
        for (hsize_t v : d) s += "[" + std::to_string(v) + "]";
        return s.empty() ? "a scalar" : s;
    }

    std::string findGroup() const {
        if (!isGroup(file_.get(), "particles")) return {};
        const Id g(H5Gopen2(file_.get(), "particles", H5P_DEFAULT), H5Gclose);
        H5G_info_t info{};
        if (!g || H5Gget_info(g.get(), &info) < 0) return {};
        for (hsize_t i = 0; i < std::min<hsize_t>(info.nlinks, 1024); ++i) {
            char buf[256] = {};
            if (H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, buf, sizeof buf - 1, H5P_DEFAULT) < 0) continue;
            if (has(g.get(), std::string(buf) + "/position")) return buf;
        }
        return {};
    }

    // An element with one value per particle: [N] fixed, or [frames][N] in time.
    std::optional<Element> perParticle(const std::string& name) const {
        auto e = openElement(particles_.get(), name);
        if (!e) return std::nullopt;
        const std::vector<hsize_t>& d = e->value.dims;
        const bool fits = e->timeDependent ? d.size() == 2 && d[0] >= frames_ && d[1] == atoms_ : d.size() == 1 && d[0] == atoms_;
        if (!fits) fail(name + " is " + shape(d) + ", expected " + (e->timeDependent ? "[frames][" : "[") + std::to_string(atoms_) + "]");
        if (!e->value.numeric()) fail(name + " holds no numbers");
        return e;
    }

    // Every other element with one number per particle may colour.
    void discoverScalars() {
        H5G_info_t info{};
        if (H5Gget_info(particles_.get(), &info) < 0) return;
        for (hsize_t i = 0; i < std::min<hsize_t>(info.nlinks, 1024); ++i) {
            char buf[256] = {};
            if (H5Lget_name_by_idx(particles_.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, buf, sizeof buf - 1, H5P_DEFAULT) < 0) continue;
            const std::string n = buf;
            if (n == "position" || n == "species" || n == "id" || n == "box") continue;
            try {
                if (auto e = perParticle(n)) scalars_.emplace(n, std::move(*e));
            } catch (const DataError&) {
                // vectors (velocity, image) and odd shapes do not colour
            }
        }
    }

    // Frame `frame` of an element with `width` numbers per particle.
    bool readPerParticle(const Element& e, std::size_t frame, hsize_t width, hid_t memType, void* out) const {
        const hsize_t n = atoms_;
        if (e.timeDependent) {
            if (width == 1) return e.value.read({frame, 0}, {1, n}, memType, out);
            return e.value.read({frame, 0, 0}, {1, n, width}, memType, out);
        }
        if (width == 1) return e.value.read({0}, {n}, memType, out);
        return e.value.read({0, 0}, {n, width}, memType, out);
    }

    // 0.56 (V/N)^(1/3) of the first frame's box edges ([3], [3][3] or time series of them).
    float touchingRadius() const {
        auto edges = openElement(particles_.get(), "box/edges");
        double e[9] = {};
        bool ok = false;
        if (edges) {
            std::vector<hsize_t> d = edges->value.dims;
            if (edges->timeDependent && !d.empty() && d[0] > 0) d.erase(d.begin());
            const bool vec = d.size() == 1 && d[0] == 3, mat = d.size() == 2 && d[0] == 3 && d[1] == 3;
            if (vec || mat) {
                std::vector<hsize_t> start(edges->value.dims.size(), 0), count = edges->value.dims;
                if (edges->timeDependent) count[0] = 1;
                ok = edges->value.numeric() && edges->value.read(start, count, H5T_NATIVE_DOUBLE, e);
                if (ok && mat) e[1] = e[4], e[2] = e[8];  // the diagonal of the box matrix
            }
        }
        const double volume = ok ? e[0] * e[1] * e[2] : 0;
        return atoms_ > 0 && volume > 0 && std::isfinite(volume) ? static_cast<float>(0.56 * std::cbrt(volume / static_cast<double>(atoms_))) : 0.5f;
    }

    std::string path_;
    std::uint64_t fileBytes_ = 0;
    Id file_, particles_;
    std::string group_;
    Element position_;
    std::optional<Element> species_, id_;
    std::map<std::string, Element> scalars_;
    std::size_t frames_ = 0;
    std::uint64_t atoms_ = 0;
    float defaultRadius_ = 0.5f;
};

} // namespace

std::unique_ptr<ParticleSource> open(const std::string& path, const std::string& group) { return std::make_unique<H5mdSource>(path, group); }

Hdf5Kind probe(const std::string& path) {
    quiet();
    const Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!f) return Hdf5Kind::Unreadable;
    return isGroup(f.get(), "h5md") ? Hdf5Kind::H5md : Hdf5Kind::Other;
}

} // namespace glyphcast::data::h5md
