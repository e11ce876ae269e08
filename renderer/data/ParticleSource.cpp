#include "renderer/data/ParticleSource.h"

#include "renderer/data/Compressed.h"
#include "renderer/data/Dcd.h"
#include "renderer/data/FileSeries.h"
#ifdef GLYPHCAST_HAVE_H5MD
#include "renderer/data/H5md.h"
#endif
#ifdef GLYPHCAST_HAVE_NETCDF
#include "renderer/data/AmberNetcdf.h"
#endif
#include "renderer/data/LammpsDump.h"
#include "renderer/data/Mmpld.h"
#include "renderer/data/Synthetic.h"
#include "renderer/data/TextFormats.h"
#include "renderer/data/TextScan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <new>

namespace glyphcast::data {
namespace {

class SyntheticSource final : public ParticleSource {
public:
    SyntheticSource(std::string spec, SyntheticParams params) : spec_(std::move(spec)), params_(std::move(params)) {}
    std::string name() const override { return spec_; }
    std::string format() const override { return "synthetic"; }
    std::size_t frameCount() const override { return 1; }
    // Two columns made from the positions, to colour by: the height (z) and the distance from
    // the set's centre.
    std::vector<std::string> attributeNames() const override { return {"height", "radial"}; }
    ParticleSet loadFrame(std::size_t frame, const LoadOptions& options) override {
        if (frame != 0) throw DataError(spec_, "", "synthetic data sets have one frame");
        if (!options.colourBy.empty() && options.colourBy != "height" && options.colourBy != "radial")
            throw DataError(spec_, "", "synthetic data sets have no attribute \"" + options.colourBy + "\" (they have height and radial)");
        ParticleSet set = generateSynthetic(params_);
        if (options.radius)
            for (ParticleType& t : set.types) t.radius = *options.radius;
        if (!options.colourBy.empty()) {
            const protocol::Box3 b = set.localCentreBounds();
            const glm::dvec3 centre = (b.lo + b.hi) * 0.5;
            const bool height = options.colourBy == "height";
            set.attribute = ParticleAttribute::accumulating(options.colourBy, set.size());
            set.forEachPosition([&](std::size_t, glm::vec3 p) {
                set.attribute->append(height ? static_cast<float>(set.origin.z + p.z) : static_cast<float>(glm::length(glm::dvec3(p) - centre)));
            });
            set.attribute->finishRange();
        }
        if (options.keepKeys) keepPlacesAsKeys(set);
        return set;
    }

private:
    std::string spec_;
    SyntheticParams params_;
};

std::string extensionOf(std::string_view path) {
    const std::size_t slash = path.find_last_of('/');
    const std::size_t dot = path.find_last_of('.');
    if (dot == std::string_view::npos || (slash != std::string_view::npos && dot < slash)) return {};
    std::string ext(path.substr(dot + 1));
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

// HDF5's signature, at 0 or after a user block of 512, 1024 or 2048 bytes (H5MD and netCDF-4).
bool isHdf5(std::string_view head) {
    static constexpr std::string_view kSignature("\x89HDF\r\n\x1a\n", 8);
    for (std::size_t at : {0u, 512u, 1024u, 2048u})
        if (head.size() >= at + 8 && head.substr(at, 8) == kSignature) return true;
    return false;
}

// The classic netCDF formats' signature: "CDF" and version 1, 2 or 5.
bool isClassicNetcdf(std::string_view head) { return head.size() >= 4 && head.substr(0, 3) == "CDF" && (head[3] == 1 || head[3] == 2 || head[3] == 5); }

[[noreturn, maybe_unused]] void notBuiltWith(const std::string& path, const char* format, const char* library) {
    throw DataError(path, "", std::string("this build reads no ") + format + ": it was built without " + library +
                                  " (install it, e.g. deploy/install-deps.sh --profile formats, and build again)");
}

std::uint64_t parseCount(const std::string& source, const std::string& key, const std::string& value) {
    // Accepts 1000000, 1e6 and 4.5e6.
    double v = 0;
    if (!text::parseNumber(std::string_view(value), v) || !(v >= 0) || v > 1e12 || v != std::floor(v))
        throw DataError(source, "", key + "=" + value + " is not a whole number");
    return static_cast<std::uint64_t>(v);
}

// One file, by the format named (or recognised by content when ""); `topology` types a DCD.
std::unique_ptr<ParticleSource> openFile(const std::string& path, std::string format, const std::string& topology, const std::string& group) {
    if (format.empty()) {
        char head[4096] = {};
        std::size_t got = 0;
        if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
            got = std::fread(head, 1, sizeof head, f);
            std::fclose(f);
        } else {
            throw DataError(path, "", "cannot open for reading");
        }
        std::string_view content(head, got);
        std::string inflated;
        if (const Compression c = compressionOf(content); c != Compression::None) {
            // A compressed text names its format by what it decompresses to (a zstd block, up
            // to 128 KiB, gives nothing until it is whole).
            std::string packed(256u << 10, '\0');
            if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
                packed.resize(std::fread(packed.data(), 1, packed.size(), f));
                std::fclose(f);
            }
            inflated = decompressHead(packed, c, sizeof head);
            content = inflated;
        }
        format = detectFormat(content, path);
        if (format.empty()) throw DataError(path, "", "unrecognised format (not MMPLD, LAMMPS dump, XYZ, GRO, PDB, DCD, H5MD or AMBER NetCDF; plain, gzip or zstd); name one with ?format=");
    }
    if (format == "mmpld") return mmpld::open(path);
    if (format == "lammps") return lammps::open(path);
    if (format == "xyz") return xyz::open(path);
    if (format == "gro") return gro::open(path);
    if (format == "pdb") return pdb::open(path);
    if (format == "dcd") return dcd::open(path, topology);
    if (format == "hdf5") {
        // H5MD, or a netCDF-4 file (HDF5 inside): the /h5md group tells them apart.
#ifdef GLYPHCAST_HAVE_H5MD
        switch (h5md::probe(path)) {
        case h5md::Hdf5Kind::Unreadable: throw DataError(path, "", "cannot open as HDF5 (damaged, cut short, or not HDF5)");
        case h5md::Hdf5Kind::H5md: return h5md::open(path, group);
        case h5md::Hdf5Kind::Other:
            try {
                return openFile(path, "netcdf", topology, group);
            } catch (const DataError& e) {
                throw DataError(path, "", std::string("an HDF5 file, but neither H5MD (no /h5md group) nor AMBER NetCDF: ") + e.what());
            }
        }
#elif defined(GLYPHCAST_HAVE_NETCDF)
        format = "netcdf";  // libnetcdf reads netCDF-4; H5MD is not built
#else
        notBuiltWith(path, "H5MD or netCDF-4", "libhdf5");
#endif
    }
    if (format == "h5md") {
#ifdef GLYPHCAST_HAVE_H5MD
        return h5md::open(path, group);
#else
        (void)group;
        notBuiltWith(path, "H5MD", "libhdf5");
#endif
    }
    if (format == "netcdf") {
#ifdef GLYPHCAST_HAVE_NETCDF
        return netcdf::open(path);
#else
        notBuiltWith(path, "NetCDF", "libnetcdf");
#endif
    }
    throw DataError(path, "", "unknown format \"" + format + "\" (known: mmpld, lammps, xyz, gro, pdb, dcd, h5md, netcdf)");
}

std::unique_ptr<ParticleSource> openOrThrow(std::string_view specText) {
    const DataSpec spec = parseDataSpec(specText);
    for (const auto& [key, value] : spec.params) {
        static constexpr std::string_view known[] = {"n", "seed", "aspect", "format", "frame", "radius", "colour", "color", "topology", "group"};
        if (std::find(std::begin(known), std::end(known), key) == std::end(known))
            throw DataError(spec.location, "", "unknown parameter \"" + key + "\" (known: n, seed, aspect, format, frame, radius, colour, topology, group)");
    }
    if (auto it = spec.params.find("radius"); it != spec.params.end()) {
        float r = 0;
        if (!text::parseNumber(std::string_view(it->second), r) || !(r > 0) || !std::isfinite(r))
            throw DataError(spec.location, "", "radius=" + it->second + " is not a positive number");
    }
    if (auto it = spec.params.find("frame"); it != spec.params.end()) {
        std::uint64_t f = 0;
        if (!text::parseNumber(std::string_view(it->second), f)) throw DataError(spec.location, "", "frame=" + it->second + " is not a frame index");
    }
    if (spec.location.rfind("synthetic:", 0) == 0) {
        SyntheticParams p;
        p.kind = spec.location.substr(10);
        if (!isSyntheticKind(p.kind)) throw DataError(spec.location, "", kUnknownSyntheticKind);
        if (auto it = spec.params.find("n"); it != spec.params.end()) p.count = parseCount(spec.location, "n", it->second);
        if (auto it = spec.params.find("seed"); it != spec.params.end()) p.seed = parseCount(spec.location, "seed", it->second);
        if (auto it = spec.params.find("aspect"); it != spec.params.end()) {
            if (!text::parseNumber(std::string_view(it->second), p.aspect) || !(p.aspect >= 0.1 && p.aspect <= 1000))
                throw DataError(spec.location, "", "aspect must be a number from 0.1 to 1000");
        }
        if (p.count == 0) throw DataError(spec.location, "", "n must be at least 1");
        return std::make_unique<SyntheticSource>(std::string(specText), p);
    }

    std::string format, topology, group;
    if (auto it = spec.params.find("group"); it != spec.params.end()) group = it->second;
    if (auto it = spec.params.find("format"); it != spec.params.end()) format = it->second;
    if (auto it = spec.params.find("topology"); it != spec.params.end()) topology = it->second;
    const std::string& path = spec.location;
    std::error_code ec;
    if (!std::filesystem::exists(path, ec) && series::isPattern(path))
        return series::open(path, [format, topology, group](const std::string& file) { return openFile(file, format, topology, group); });
    if (!std::filesystem::exists(path, ec)) throw DataError(path, "", "no such file or data set (synthetic sets are synthetic:crack, synthetic:ablation, synthetic:random, synthetic:fcc)");
    std::unique_ptr<ParticleSource> source = openFile(path, format, topology, group);
    if (!topology.empty() && source->format() != "dcd")
        throw DataError(path, "", "topology= types a DCD trajectory; a " + source->format() + " file names its own types");
    if (!group.empty() && source->format() != "h5md") throw DataError(path, "", "group= names an H5MD particle group; this is a " + source->format() + " file");
    return source;
}

} // namespace

DataSpec parseDataSpec(std::string_view text) {
    DataSpec spec;
    std::error_code ec;
    const std::size_t q = text.find('?');
    if (q == std::string_view::npos || std::filesystem::exists(std::string(text), ec)) {
        spec.location = std::string(text);
        return spec;
    }
    spec.location = std::string(text.substr(0, q));
    std::string_view rest = text.substr(q + 1);
    while (!rest.empty()) {
        const std::size_t amp = rest.find('&');
        const std::string_view pair = rest.substr(0, amp);
        const std::size_t eq = pair.find('=');
        if (!pair.empty()) {
            std::string key(pair.substr(0, eq));
            std::string value = eq == std::string_view::npos ? std::string() : std::string(pair.substr(eq + 1));
            spec.params[key] = value;
        }
        if (amp == std::string_view::npos) break;
        rest.remove_prefix(amp + 1);
    }
    return spec;
}

std::string detectFormat(std::string_view head, std::string_view path) {
    if (head.size() >= 6 && head.substr(0, 6) == std::string_view("MMPLD\0", 6)) return "mmpld";
    const std::string_view trimmed = text::trim(head.substr(0, std::min<std::size_t>(head.size(), 64)));
    if (trimmed.substr(0, 5) == "ITEM:") return "lammps";
    if (dcd::looksLike(head)) return "dcd";
    if (isHdf5(head)) return "hdf5";
    if (isClassicNetcdf(head)) return "netcdf";
    if (pdb::looksLike(head)) return "pdb";
    if (xyz::looksLike(head)) return "xyz";
    if (gro::looksLike(head)) return "gro";
    std::string_view named = path;  // "dump.lammpstrj.gz" is named by its ".lammpstrj"
    for (std::string_view suffix : {".gz", ".zst", ".zstd"})
        if (named.size() > suffix.size() && named.substr(named.size() - suffix.size()) == suffix) named.remove_suffix(suffix.size());
    const std::string ext = extensionOf(named);
    if (ext == "mmpld") return "mmpld";
    if (ext == "lammpstrj" || ext == "dump" || ext == "lammps") return "lammps";
    if (ext == "xyz" || ext == "extxyz") return "xyz";
    if (ext == "gro") return "gro";
    if (ext == "pdb" || ext == "ent") return "pdb";
    if (ext == "dcd") return "dcd";
    if (ext == "h5md" || ext == "h5") return "h5md";
    if (ext == "nc" || ext == "ncdf" || ext == "netcdf") return "netcdf";
    return {};
}

void applySpecParams(const DataSpec& spec, LoadOptions& options, std::size_t& frame) {
    if (auto it = spec.params.find("radius"); it != spec.params.end() && !options.radius) {
        float r = 0;
        if (text::parseNumber(std::string_view(it->second), r)) options.radius = r;
    }
    for (const char* key : {"colour", "color"})
        if (auto it = spec.params.find(key); it != spec.params.end() && options.colourBy.empty()) options.colourBy = it->second;
    if (auto it = spec.params.find("frame"); it != spec.params.end() && frame == 0) {
        std::uint64_t f = 0;
        if (text::parseNumber(std::string_view(it->second), f)) frame = static_cast<std::size_t>(f);
    }
}

DataResult<std::unique_ptr<ParticleSource>> openSource(std::string_view spec) noexcept {
    try {
        return openOrThrow(spec);
    } catch (const DataError& e) {
        return e;
    } catch (const std::bad_alloc&) {
        return DataError(std::string(spec), "", "out of memory while opening");
    } catch (const std::exception& e) {
        return DataError(std::string(spec), "", e.what());
    }
}

DataResult<ParticleSet> loadFrame(ParticleSource& source, std::size_t frame, const LoadOptions& options) noexcept {
    try {
        return source.loadFrame(frame, options);
    } catch (const DataError& e) {
        return e;
    } catch (const std::bad_alloc&) {
        return DataError(source.name(), "", "out of memory while loading frame " + std::to_string(frame));
    } catch (const std::exception& e) {
        return DataError(source.name(), "", e.what());
    }
}

} // namespace glyphcast::data