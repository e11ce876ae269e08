#include "renderer/data/AmberNetcdf.h"

#include "renderer/data/FrameAssembly.h"

#include <netcdf.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <optional>

namespace glyphcast::data::netcdf {
namespace {

// libnetcdf keeps global state without locks: one call at a time, process-wide.
std::mutex& library() {
    static std::mutex m;
    return m;
}

constexpr std::uint64_t kMaxExpansion = 1000;  // as for H5MD: a frame's claim against the file's bytes

// libnetcdf's classic reader allocates what the header's counts say before it checks them
// against the file (a 100-byte file can ask for 9 GB: found by fuzz-loaders), so the header
// is walked here first (the classic format specification, CDF-1, -2 and -5): every count of
// dimensions, attributes, variables, name bytes and values must fit in the bytes left. Returns
// why not, or "" when it does.
std::string checkClassicHeader(const std::string& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return "cannot open for reading";
    std::string head(1u << 20, '\0');  // a header past 1 MiB is read by libnetcdf alone
    head.resize(std::fread(head.data(), 1, head.size(), f));
    std::fseek(f, 0, SEEK_END);
    const long size = std::ftell(f);
    std::fclose(f);
    if (head.size() < 4 || head.compare(0, 3, "CDF") != 0) return {};  // netCDF-4: HDF5 checks itself
    const int version = head[3];
    const std::size_t countBytes = version == 5 ? 8 : 4;
    const std::uint64_t fileBytes = size > 0 ? static_cast<std::uint64_t>(size) : 0;
    std::size_t at = 4;
    bool truncatedView = false;
    auto need = [&](std::uint64_t n) {
        if (head.size() - at < n) {
            truncatedView = head.size() < fileBytes;  // ran past what was read, not the file
            return false;
        }
        return true;
    };
    auto number = [&](std::size_t bytes, std::uint64_t& v) {
        if (!need(bytes)) return false;
        v = 0;
        for (std::size_t i = 0; i < bytes; ++i) v = v << 8 | static_cast<unsigned char>(head[at + i]);
        at += bytes;
        return true;
    };
    // A count of items each at least `least` bytes long, checked against the file's size.
    auto count = [&](std::uint64_t& n, std::uint64_t least) { return number(countBytes, n) && n <= (fileBytes - std::min<std::uint64_t>(at, fileBytes)) / least; };
    auto name = [&]() {
        std::uint64_t n = 0;
        if (!count(n, 1)) return false;
        const std::uint64_t padded = (n + 3) / 4 * 4;
        if (!need(padded)) return false;
        at += padded;
        return true;
    };
    auto typeSize = [](std::uint64_t t) -> std::uint64_t {
        switch (t) {
        case 1: case 2: case 7: return 1;   // byte, char, ubyte
        case 3: case 8: return 2;           // short, ushort
        case 4: case 5: case 9: return 4;   // int, float, uint
        case 6: case 10: case 11: return 8; // double, int64, uint64
        default: return 0;
        }
    };
    auto attributes = [&]() {
        std::uint64_t tag = 0, n = 0;
        if (!number(4, tag) || !count(n, 12)) return false;
        if (tag != 0 && tag != 0x0C) return false;
        for (std::uint64_t i = 0; i < n; ++i) {
            std::uint64_t type = 0, values = 0;
            if (!name() || !number(4, type) || typeSize(type) == 0 || !count(values, typeSize(type))) return false;
            const std::uint64_t padded = (values * typeSize(type) + 3) / 4 * 4;
            if (!need(padded)) return false;
            at += padded;
        }
        return true;
    };
    std::uint64_t records = 0, tag = 0, dims = 0, vars = 0;
    const char* bad = nullptr;
    if (!number(countBytes, records)) bad = "numrecs";
    else if (!number(4, tag) || (tag != 0 && tag != 0x0A) || !count(dims, 8)) bad = "the dimension list";
    for (std::uint64_t i = 0; !bad && i < dims; ++i) {
        std::uint64_t length = 0;
        if (!name() || !number(countBytes, length)) bad = "a dimension";
    }
    if (!bad && !attributes()) bad = "the global attributes";
    if (!bad && (!number(4, tag) || (tag != 0 && tag != 0x0B) || !count(vars, 16))) bad = "the variable list";
    for (std::uint64_t i = 0; !bad && i < vars; ++i) {
        std::uint64_t rank = 0, type = 0, vsize = 0, begin = 0;
        if (!name() || !count(rank, 4) || rank > 1024 || !need(rank * 4)) bad = "a variable";
        else if ((at += rank * 4, !attributes())) bad = "a variable's attributes";
        else if (!number(4, type) || typeSize(type) == 0 || !number(countBytes, vsize) || !number(version == 1 ? 4 : 8, begin)) bad = "a variable";
    }
    if (bad && !truncatedView) return std::string("its classic header is damaged or lies (at ") + bad + ", byte " + std::to_string(at) + ")";
    return {};
}

struct Variable {
    int id = -1;
    std::vector<int> dims;
    nc_type type = NC_NAT;
};

class NetcdfSource final : public ParticleSource {
public:
    explicit NetcdfSource(const std::string& path) : path_(path) {
        if (const std::string why = checkClassicHeader(path); !why.empty()) fail("cannot open as NetCDF: " + why);
        std::lock_guard lock(library());
        check(nc_open(path.c_str(), NC_NOWRITE, &nc_), "cannot open as NetCDF");
        opened_ = true;
        int format = 0;
        if (nc_inq_format(nc_, &format) == NC_NOERR) classic_ = format != NC_FORMAT_NETCDF4 && format != NC_FORMAT_NETCDF4_CLASSIC;
        const std::string conventions = textAttribute(NC_GLOBAL, "Conventions");
        if (conventions.find("AMBER") == std::string::npos)
            fail("not an AMBER NetCDF trajectory (its Conventions attribute is \"" + conventions + "\", not AMBER)");
        frameDim_ = dimension("frame");
        atomDim_ = dimension("atom");
        spatialDim_ = dimension("spatial");
        if (frameDim_ < 0 || atomDim_ < 0 || spatialDim_ < 0) fail("no frame, atom or spatial dimension");
        if (length(spatialDim_) != 3) fail("spatial has " + std::to_string(length(spatialDim_)) + " entries, not 3");
        atoms_ = length(atomDim_);
        std::error_code ec;
        const std::uint64_t bytes = std::filesystem::file_size(path, ec);
        if (atoms_ == 0 || atoms_ > 0x7fffffffull) fail("atom dimension is " + std::to_string(atoms_) + " (1 to 2^31 - 1)");
        if (atoms_ * 12 > kMaxExpansion * std::max<std::uint64_t>(bytes, 1024))
            fail("atom dimension claims " + std::to_string(atoms_) + " atoms, more than a file of " + std::to_string(bytes) + " bytes holds");
        auto coords = variable("coordinates");
        if (!coords) fail("no coordinates variable");
        coordinates_ = *coords;
        if (coordinates_.dims != std::vector<int>{frameDim_, atomDim_, spatialDim_}) fail("coordinates is not [frame][atom][spatial]");
        scale_ = numberAttribute(coordinates_.id, "scale_factor").value_or(1.0);
        type_ = perAtom("type");
        if (!type_) type_ = perAtom("atom_types");
        id_ = perAtom("id");
        time_ = variable("time");
        if (time_ && time_->dims != std::vector<int>{frameDim_}) time_.reset();
        if (auto cell = variable("cell_lengths"); cell && cell->dims.size() == 2 && cell->dims[0] == frameDim_) cell_ = cell;
        discoverScalars();
        frames_ = framesInFile(length(frameDim_));
        if (frames_ == 0) fail("no frames");
        defaultRadius_ = touchingRadius();
    }

    ~NetcdfSource() override {
        std::lock_guard lock(library());
        if (opened_) nc_close(nc_);
    }

    std::string name() const override { return path_; }
    std::string format() const override { return "netcdf"; }
    std::size_t frameCount() const override { return frames_; }
    std::vector<std::string> attributeNames() const override {
        std::vector<std::string> names;
        for (const auto& [n, v] : scalars_) names.push_back(n);
        return names;
    }

    FrameLabel frameLabel(std::size_t frame) const override {
        FrameLabel label;
        if (!time_ || frame >= frames_) return label;
        std::lock_guard lock(library());
        double t = 0;
        const std::size_t start = frame, count = 1;
        if (nc_get_vara_double(nc_, time_->id, &start, &count, &t) == NC_NOERR && std::isfinite(t)) label.time = t;
        return label;
    }

    bool followable() const override { return classic_; }

    std::size_t refresh() override {
        if (!classic_) return 0;
        std::lock_guard lock(library());
        if (broken_) throw *broken_;
        // For a reader, nc_sync reads the header again: the record count a writer has reached.
        if (nc_sync(nc_) != NC_NOERR) return 0;
        const std::size_t now = framesInFile(length(frameDim_));
        if (now < frames_) {
            broken_ = DataError(path_, "", "the file now has " + std::to_string(now) + " frames, " + std::to_string(frames_) +
                                               " were read: it was cut or rewritten; open the data set again");
            throw *broken_;
        }
        const std::size_t added = now - frames_;
        frames_ = now;
        return added;
    }

    ParticleSet loadFrame(std::size_t frame, const LoadOptions& options) override {
        if (frame >= frames_) throw DataError(path_, "", "frame " + std::to_string(frame) + " does not exist (the file has " + std::to_string(frames_) + ")");
        const Variable* colour = nullptr;
        if (!options.colourBy.empty()) {
            auto it = scalars_.find(options.colourBy);
            if (it == scalars_.end()) throw DataError(path_, "", "cannot colour by \"" + options.colourBy + "\": no such per-atom variable");
            colour = &it->second;
        }
        const std::size_t n = static_cast<std::size_t>(atoms_);
        std::vector<double> xyz(n * 3);
        std::vector<long long> types, ids;
        std::vector<float> values;
        {
            std::lock_guard lock(library());
            if (broken_) throw *broken_;
            const std::size_t start[3] = {frame, 0, 0}, count[3] = {1, n, 3};
            check(nc_get_vara_double(nc_, coordinates_.id, start, count, xyz.data()), "cannot read coordinates of frame " + std::to_string(frame));
            if (type_) {
                types.resize(n);
                check(readPerAtom(*type_, frame, types.data()), "cannot read type of frame " + std::to_string(frame));
            }
            if (id_ && options.keepKeys) {
                ids.resize(n);
                check(readPerAtom(*id_, frame, ids.data()), "cannot read id of frame " + std::to_string(frame));
            }
            if (colour) {
                values.resize(n);
                check(readPerAtom(*colour, frame, values.data()), "cannot read " + options.colourBy + " of frame " + std::to_string(frame));
            }
        }
        for (long long& t : types) {
            if (t < 1 || t > 256) fail("type " + std::to_string(t) + " is not an integer from 1 to 256");
            --t;
        }
        AtomColumns c;
        c.atoms = n;
        c.xyz = xyz.data();
        c.scale = scale_;
        c.types = types.empty() ? nullptr : types.data();
        c.ids = ids.empty() ? nullptr : ids.data();
        c.keepKeys = options.keepKeys;
        c.values = colour ? values.data() : nullptr;
        c.valueName = options.colourBy;
        AssembledFrame frameSet = assembleFrame(c);
        finishTypedFrame(frameSet.set, frameSet.typeCount, true, "type", defaultRadius_, options.radius);
        return std::move(frameSet.set);
    }

private:
    [[noreturn]] void fail(const std::string& why) const { throw DataError(path_, "", why); }
    void check(int status, const std::string& what) const {
        if (status != NC_NOERR) fail(what + ": " + nc_strerror(status));
    }

    int dimension(const char* name) const {
        int id = -1;
        return nc_inq_dimid(nc_, name, &id) == NC_NOERR ? id : -1;
    }
    std::size_t length(int dim) const {
        std::size_t n = 0;
        return nc_inq_dimlen(nc_, dim, &n) == NC_NOERR ? n : 0;
    }
    std::optional<Variable> variable(const std::string& name) const {
        Variable v;
        int rank = 0;
        if (nc_inq_varid(nc_, name.c_str(), &v.id) != NC_NOERR || nc_inq_varndims(nc_, v.id, &rank) != NC_NOERR || rank < 0 || rank > NC_MAX_VAR_DIMS)
            return std::nullopt;
        v.dims.resize(static_cast<std::size_t>(rank));
        if (nc_inq_vardimid(nc_, v.id, v.dims.data()) != NC_NOERR || nc_inq_vartype(nc_, v.id, &v.type) != NC_NOERR) return std::nullopt;
        return v;
    }
    static bool numeric(nc_type t) { return t != NC_CHAR && t != NC_STRING && t > NC_NAT && t <= NC_UINT64; }

    std::string textAttribute(int var, const char* name) const {
        std::size_t len = 0;
        nc_type t = NC_NAT;
        if (nc_inq_att(nc_, var, name, &t, &len) != NC_NOERR || t != NC_CHAR || len > 4096) return {};
        std::string s(len, '\0');
        if (nc_get_att_text(nc_, var, name, s.data()) != NC_NOERR) return {};
        return s;
    }
    std::optional<double> numberAttribute(int var, const char* name) const {
        std::size_t len = 0;
        nc_type t = NC_NAT;
        double v = 0;
        if (nc_inq_att(nc_, var, name, &t, &len) != NC_NOERR || len != 1 || !numeric(t) || nc_get_att_double(nc_, var, name, &v) != NC_NOERR || !std::isfinite(v))
            return std::nullopt;
        return v;
    }

    // A numeric variable with one value an atom: [frame][atom] or [atom].
    std::optional<Variable> perAtom(const std::string& name) const {
        auto v = variable(name);
        if (!v || !numeric(v->type)) return std::nullopt;
        if (v->dims == std::vector<int>{frameDim_, atomDim_} || v->dims == std::vector<int>{atomDim_}) return v;
        return std::nullopt;
    }

    void discoverScalars() {
        int count = 0;
        if (nc_inq_nvars(nc_, &count) != NC_NOERR) return;
        for (int i = 0; i < std::min(count, 4096); ++i) {
            char buf[NC_MAX_NAME + 1] = {};
            if (nc_inq_varname(nc_, i, buf) != NC_NOERR) continue;
            const std::string n = buf;
            if (n == "type" || n == "atom_types" || n == "id") continue;
            if (auto v = perAtom(n)) scalars_.emplace(n, *v);
        }
    }

    template <class T>
    int readPerAtom(const Variable& v, std::size_t frame, T* out) const {
        const std::size_t n = static_cast<std::size_t>(atoms_);
        if (v.dims.size() == 1) {
            const std::size_t start = 0;
            if constexpr (std::is_same_v<T, float>) return nc_get_vara_float(nc_, v.id, &start, &n, out);
            else return nc_get_vara_longlong(nc_, v.id, &start, &n, out);
        }
        const std::size_t start[2] = {frame, 0}, count[2] = {1, n};
        if constexpr (std::is_same_v<T, float>) return nc_get_vara_float(nc_, v.id, start, count, out);
        else return nc_get_vara_longlong(nc_, v.id, start, count, out);
    }

    // Of `records` frames the header counts, those the file's bytes can hold. A classic file
    // cut short still counts them all, and libnetcdf reads what is missing as zeros; its
    // records need at least the fixed variables plus `records` times the record size (each
    // variable's bytes padded to 4, but for a lone one) after a header of at least 32 bytes. (A cut of fewer bytes
    // than the header's real size is not caught.) netCDF-4 reads fail on missing data instead.
    std::size_t framesInFile(std::size_t records) const {
        if (!classic_) return records;
        std::error_code ec;
        const std::uint64_t bytes = std::filesystem::file_size(path_, ec);
        int count = 0, unlimited = -1;
        if (ec || nc_inq_nvars(nc_, &count) != NC_NOERR || nc_inq_unlimdim(nc_, &unlimited) != NC_NOERR) return records;
        std::uint64_t fixed = 0, record = 0, unpadded = 0;
        int recordVars = 0;
        for (int v = 0; v < count; ++v) {
            int rank = 0;
            nc_type type = NC_NAT;
            std::size_t size = 0;
            if (nc_inq_varndims(nc_, v, &rank) != NC_NOERR || rank > NC_MAX_VAR_DIMS || nc_inq_vartype(nc_, v, &type) != NC_NOERR ||
                nc_inq_type(nc_, type, nullptr, &size) != NC_NOERR)
                return records;
            std::vector<int> dims(static_cast<std::size_t>(rank));
            if (rank > 0 && nc_inq_vardimid(nc_, v, dims.data()) != NC_NOERR) return records;
            const bool isRecord = rank > 0 && dims[0] == unlimited;
            std::uint64_t n = size;
            for (std::size_t d = isRecord ? 1 : 0; d < dims.size(); ++d) n *= length(dims[d]);
            if (isRecord) unpadded += n;
            n = (n + 3) / 4 * 4;
            (isRecord ? record : fixed) += n;
            recordVars += isRecord;
        }
        if (recordVars == 1) record = unpadded;  // a lone record variable is not padded
        if (record == 0 || bytes < 32 + fixed) return records;
        return static_cast<std::size_t>(std::min<std::uint64_t>(records, (bytes - 32 - fixed) / record));
    }

    // 0.56 (V/N)^(1/3) of the first frame's cell lengths.
    float touchingRadius() const {
        if (!cell_) return 0.5f;
        double len[3] = {};
        const std::size_t start[2] = {0, 0}, count[2] = {1, 3};
        if (length(cell_->dims[1]) != 3 || nc_get_vara_double(nc_, cell_->id, start, count, len) != NC_NOERR) return 0.5f;
        const double volume = len[0] * len[1] * len[2];
        return volume > 0 && std::isfinite(volume) ? static_cast<float>(0.56 * std::cbrt(volume / static_cast<double>(atoms_))) : 0.5f;
    }

    std::string path_;
    int nc_ = -1;
    bool opened_ = false, classic_ = false;
    int frameDim_ = -1, atomDim_ = -1, spatialDim_ = -1;
    std::uint64_t atoms_ = 0;
    std::size_t frames_ = 0;
    Variable coordinates_;
    double scale_ = 1.0;
    std::optional<Variable> type_, id_, time_, cell_;
    std::map<std::string, Variable> scalars_;
    float defaultRadius_ = 0.5f;
    std::optional<DataError> broken_;
};

} // namespace

std::unique_ptr<ParticleSource> open(const std::string& path) { return std::make_unique<NetcdfSource>(path); }

} // namespace glyphcast::data::netcdf
