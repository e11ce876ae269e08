// Loader and generator throughput (issue 2's targets: LAMMPS text >= 50 MB/s, synthetic
// >= 10M particles/s, MMPLD mapped and copied once). Run:
//   build/tests/glyphcast-bench-data --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Inputs are generated once into $TMPDIR and removed at exit.

#include "renderer/data/CellGrid.h"
#include "renderer/data/Mmpld.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/data/PreparedFrame.h"
#include "renderer/data/Synthetic.h"

#include <benchmark/benchmark.h>
#include <zlib.h>
#include <zstd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>

namespace glyphcast {
namespace {

namespace fs = std::filesystem;

const fs::path& workDir() {
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("glyphcast-bench-" + std::to_string(::getpid()));
        fs::create_directories(d);
        return d;
    }();
    return dir;
}

struct Cleanup {
    ~Cleanup() {
        std::error_code ec;
        fs::remove_all(workDir(), ec);
    }
} cleanup;

// A LAMMPS "dump custom" of `n` atoms as LAMMPS writes them (%g-style, 6 significant digits).
const std::string& lammpsFile(std::size_t n) {
    static std::map<std::size_t, std::string> paths;
    std::string& path = paths[n];
    if (!path.empty()) return path;
    const data::ParticleSet s = data::generateSynthetic({"crack", n, 1, 2.0});
    path = (workDir() / ("crack-" + std::to_string(n) + ".lammpstrj")).string();
    std::FILE* f = std::fopen(path.c_str(), "w");
    const protocol::Box3 b = s.centreBounds();
    std::fprintf(f, "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n%zu\nITEM: BOX BOUNDS pp pp pp\n%g %g\n%g %g\n%g %g\nITEM: ATOMS id type x y z c_pe\n", s.size(),
                 b.lo.x, b.hi.x, b.lo.y, b.hi.y, b.lo.z, b.hi.z);
    for (std::size_t i = 0; i < s.size(); ++i)
        std::fprintf(f, "%zu 1 %g %g %g %g\n", i + 1, s.positions[i].x, s.positions[i].y, s.positions[i].z, -3.36 + 0.001 * static_cast<double>(i % 1000));
    std::fclose(f);
    return path;
}

const std::string& xyzFile(std::size_t n) {
    static std::string path;
    if (!path.empty()) return path;
    const data::ParticleSet s = data::generateSynthetic({"crack", n, 1, 2.0});
    path = (workDir() / "crack.xyz").string();
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fprintf(f, "%zu\ncrack\n", s.size());
    for (const glm::vec3& p : s.positions) std::fprintf(f, "Al %.5f %.5f %.5f\n", p.x, p.y, p.z);
    std::fclose(f);
    return path;
}

const std::string& mmpldFile(std::size_t n) {
    static std::map<std::size_t, std::string> paths;
    std::string& path = paths[n];
    if (!path.empty()) return path;
    path = (workDir() / ("crack-" + std::to_string(n) + ".mmpld")).string();
    data::mmpld::write(path, {data::mmpld::frameFromParticles(data::generateSynthetic({"crack", n, 1, 2.0}))});
    return path;
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

// The 1M-atom dump twice over (two timesteps), gzip level 6 (LAMMPS's custom/gz default) or
// zstd level 3 (its custom/zstd default): the second timestep is what a load reads.
const std::string& compressedFile(const char* codec) {
    static std::map<std::string, std::string> paths;
    std::string& path = paths[codec];
    if (!path.empty()) return path;
    const std::string one = slurp(lammpsFile(1'000'000)), text = one + one;
    std::string packed;
    if (std::strcmp(codec, "gz") == 0) {
        z_stream z{};
        deflateInit2(&z, 6, Z_DEFLATED, 31, 8, Z_DEFAULT_STRATEGY);
        packed.resize(deflateBound(&z, static_cast<uLong>(text.size())));
        z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
        z.avail_in = static_cast<uInt>(text.size());
        z.next_out = reinterpret_cast<Bytef*>(packed.data());
        z.avail_out = static_cast<uInt>(packed.size());
        deflate(&z, Z_FINISH);
        packed.resize(z.total_out);
        deflateEnd(&z);
    } else {
        packed.resize(ZSTD_compressBound(text.size()));
        packed.resize(ZSTD_compress(packed.data(), packed.size(), text.data(), text.size(), 3));
    }
    path = (workDir() / (std::string("crack-2x1M.lammpstrj.") + codec)).string();
    std::ofstream(path, std::ios::binary) << packed;
    return path;
}
const std::string& gzipFile(std::size_t) { return compressedFile("gz"); }
const std::string& zstdFile(std::size_t) { return compressedFile("zst"); }

// A DCD (CHARMM layout, little-endian, with a unit cell) of `n` atoms, one frame.
const std::string& dcdFile(std::size_t n) {
    static std::map<std::size_t, std::string> paths;
    std::string& path = paths[n];
    if (!path.empty()) return path;
    const data::ParticleSet s = data::generateSynthetic({"crack", n, 1, 2.0});
    path = (workDir() / ("crack-" + std::to_string(n) + ".dcd")).string();
    std::ofstream out(path, std::ios::binary);
    auto record = [&](const void* p, std::uint32_t bytes) {
        out.write(reinterpret_cast<const char*>(&bytes), 4);
        out.write(static_cast<const char*>(p), bytes);
        out.write(reinterpret_cast<const char*>(&bytes), 4);
    };
    char head[84] = "CORD";
    const std::int32_t icntrl[20] = {1, 0, 1, 1, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 24};
    std::memcpy(head + 4, icntrl, sizeof icntrl);
    record(head, 84);
    char title[84] = {1, 0, 0, 0};
    record(title, 84);
    const auto atoms = static_cast<std::uint32_t>(s.size());
    record(&atoms, 4);
    const protocol::Box3 b = s.centreBounds();
    const double cell[6] = {b.hi.x - b.lo.x, 90, b.hi.y - b.lo.y, 90, 90, b.hi.z - b.lo.z};
    record(cell, 48);
    std::vector<float> axis(s.size());
    for (int k = 0; k < 3; ++k) {
        for (std::size_t i = 0; i < s.size(); ++i) axis[i] = s.positions[i][k];
        record(axis.data(), atoms * 4);
    }
    return path;
}

void loadFile(benchmark::State& state, const std::string& path, const data::LoadOptions& options = {}) {
    const auto bytes = static_cast<std::int64_t>(fs::file_size(path));
    std::size_t particles = 0;
    for (auto _ : state) {
        auto src = std::get<std::unique_ptr<data::ParticleSource>>(data::openSource(path));
        auto set = data::loadFrame(*src, 0, options);
        particles = std::get<data::ParticleSet>(set).size();
        benchmark::DoNotOptimize(particles);
    }
    state.SetBytesProcessed(state.iterations() * bytes);
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(particles));
}

void BM_LammpsText(benchmark::State& state) { loadFile(state, lammpsFile(2'000'000)); }
void BM_LammpsTextWithAttribute(benchmark::State& state) {
    data::LoadOptions o;
    o.colourBy = "c_pe";
    loadFile(state, lammpsFile(2'000'000), o);
}
void BM_XyzText(benchmark::State& state) {
    data::LoadOptions o;
    o.threads = static_cast<unsigned>(state.range(0));  // parsing threads
    loadFile(state, xyzFile(2'000'000), o);
}
void BM_Mmpld(benchmark::State& state) { loadFile(state, mmpldFile(10'000'000)); }

void BM_Synthetic(benchmark::State& state, const char* kind) {
    const auto n = static_cast<std::uint64_t>(state.range(0));
    for (auto _ : state) {
        data::ParticleSet s = data::generateSynthetic({kind, n, 1, 2.0});
        benchmark::DoNotOptimize(s.positions.data());
    }
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}

void BM_GridBuild(benchmark::State& state) {
    const data::ParticleSet source = data::generateSynthetic({"crack", static_cast<std::uint64_t>(state.range(0)), 1, 2.0});
    for (auto _ : state) {
        state.PauseTiming();
        data::ParticleSet s = source;
        state.ResumeTiming();
        data::CellGrid g = data::CellGrid::build(s, {15, 15, 15});
        benchmark::DoNotOptimize(g.cells().data());
    }
    state.SetItemsProcessed(state.iterations() * state.range(0));
}

// A timestep made ready for the render thread as a loader thread makes it (TimestepCache):
// read, parsed and gridded (data::prepareFrame), on range(0) threads. Timesteps a second are
// 1000 / the time.
// Of a file of several timesteps (the compressed ones), the last is loaded.
void BM_TimestepReady(benchmark::State& state, const std::string& (*file)(std::size_t)) {
    const std::string& path = file(1'000'000);
    const auto threads = static_cast<unsigned>(state.range(0));
    auto src = std::get<std::unique_ptr<data::ParticleSource>>(data::openSource(path));
    const std::size_t last = src->frameCount() - 1;
    data::LoadOptions options;
    options.threads = threads;
    for (auto _ : state) {
        data::ParticleSet set = std::get<data::ParticleSet>(data::loadFrame(*src, last, options));
        const glm::ivec3 grid = data::GridSpec{}.resolve(set.centreBounds());
        data::PreparedFrame frame = data::prepareFrame(std::move(set), grid, data::PositionStorage::Float, threads);
        benchmark::DoNotOptimize(frame.grid.cells().data());
    }
    state.counters["timesteps/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_TimestepReady, lammps_1M, lammpsFile)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_TimestepReady, mmpld_1M, mmpldFile)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_TimestepReady, dcd_1M, dcdFile)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_TimestepReady, lammps_gz_1M, gzipFile)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_TimestepReady, lammps_zst_1M, zstdFile)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK(BM_GridBuild)->Arg(4'456'963)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LammpsText)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LammpsTextWithAttribute)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_XyzText)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Mmpld)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Synthetic, crack, "crack")->Arg(10'000'000)->Arg(100'000'000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Synthetic, ablation, "ablation")->Arg(10'000'000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Synthetic, random, "random")->Arg(10'000'000)->Unit(benchmark::kMillisecond);

} // namespace
} // namespace glyphcast

BENCHMARK_MAIN();
