// glyphcast-bench memory: host and GPU bytes per particle for every loader and load option.

#include "server/tools/Bench.h"
#include "server/tools/PeakMemory.h"
#include "server/tools/CommandLine.h"
#include "server/tools/Median.h"

#include "renderer/data/Mmpld.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/data/Synthetic.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/Scene.h"

#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <thread>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <sys/resource.h>
#include <unistd.h>

namespace glyphcast::tools {
namespace {

constexpr const char* kSynopsis = R"(usage: glyphcast-bench memory [--particles N] [--data SPEC [--positions float|16bit [--threads N] [--runs K]]] [--egl-device N]

Writes a small file of every format glyphcast reads (N particles each, default 100000, in a
temporary folder), loads each with the load options that change what is kept, and prints the
bytes per particle of the scene on the host (particle arrays and the culling grid) and on the
GPU (particle buffers and block boxes), with float and with 16-bit positions (--positions
16bit), the largest move quantizing made, and what each option keeps. Also the synthetic
generators. --data SPEC measures that one data set instead (e.g. synthetic:crack?n=100000000).

With --positions, --data SPEC is loaded and made a scene with that storage twice, the grid built
and the GPU copy uploaded on 1 thread and then on N (--threads, default: the machine's), both
timed (K times each, alternately, and the medians taken: --runs, default 1); then one iso frame is rendered at 1024 x 1024, and the process's peak resident memory is
set against the scene's host bytes plus its GPU copy (host memory on llvmpipe).)";

struct Case {
    std::string what;  // the file and option, in words
    std::string spec;  // what glyphcast-render --data takes
    data::LoadOptions options;
};

std::string lammps(std::size_t n, bool radius) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(0.0f, 100.0f);
    std::string s = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n" + std::to_string(n) + "\nITEM: BOX BOUNDS pp pp pp\n0 100\n0 100\n0 100\n";
    s += radius ? "ITEM: ATOMS id type x y z radius c_pe\n" : "ITEM: ATOMS id type x y z c_pe\n";
    char line[160];
    for (std::size_t i = 0; i < n; ++i) {
        if (radius)
            std::snprintf(line, sizeof line, "%zu %zu %.4f %.4f %.4f %.3f %.3f\n", i + 1, i % 2 + 1, u(rng), u(rng), u(rng), 0.3 + 0.1 * (i % 3), -3.0 + 0.001 * static_cast<double>(i % 997));
        else
            std::snprintf(line, sizeof line, "%zu %zu %.4f %.4f %.4f %.3f\n", i + 1, i % 2 + 1, u(rng), u(rng), u(rng), -3.0 + 0.001 * static_cast<double>(i % 997));
        s += line;
    }
    return s;
}

std::string xyz(std::size_t n) {
    std::mt19937 rng(2);
    std::uniform_real_distribution<float> u(0.0f, 50.0f);
    static const char* species[] = {"C", "O", "H"};
    std::string s = std::to_string(n) + "\nframe 0\n";
    char line[96];
    for (std::size_t i = 0; i < n; ++i) {
        std::snprintf(line, sizeof line, "%s %.4f %.4f %.4f\n", species[i % 3], u(rng), u(rng), u(rng));
        s += line;
    }
    return s;
}

std::string gro(std::size_t n) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0.0f, 9.0f);
    std::string s = "generated\n" + std::to_string(n) + "\n";
    char line[96];
    for (std::size_t i = 0; i < n; ++i) {
        std::snprintf(line, sizeof line, "%5zuSOL  %5s%5zu%8.3f%8.3f%8.3f\n", (i / 3 + 1) % 100000, i % 3 ? "HW" : "OW", (i + 1) % 100000, u(rng), u(rng), u(rng));
        s += line;
    }
    return s + "   9.00000   9.00000   9.00000\n";
}

std::string pdb(std::size_t n) {
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> u(0.0f, 99.0f);
    static const char* elements[] = {"C", "N", "O", "S"};
    std::string s;
    char line[96];
    for (std::size_t i = 0; i < n; ++i) {
        std::snprintf(line, sizeof line, "ATOM  %5zu  %-3s ALA A%4zu    %8.3f%8.3f%8.3f  1.00  0.00          %2s\n", (i + 1) % 100000, elements[i % 4],
                      (i / 10 + 1) % 10000, u(rng), u(rng), u(rng), elements[i % 4]);
        s += line;
    }
    return s + "END\n";
}

void writeMmpld(const std::string& path, std::size_t n, bool withRadiusAndColour) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 100.0f);
    data::mmpld::List list;
    list.vertexType = withRadiusAndColour ? data::mmpld::VertexType::FloatXyzr : data::mmpld::VertexType::FloatXyz;
    list.colourType = withRadiusAndColour ? data::mmpld::ColourType::Rgba8 : data::mmpld::ColourType::None;
    list.globalRadius = 0.5f;
    list.count = n;
    list.bounds[3] = list.bounds[4] = list.bounds[5] = 100.0f;
    list.data.resize(n * list.stride());
    for (std::size_t i = 0; i < n; ++i) {
        float v[4] = {u(rng), u(rng), u(rng), 0.4f + 0.1f * static_cast<float>(i % 3)};
        std::uint8_t* p = list.data.data() + i * list.stride();
        std::memcpy(p, v, withRadiusAndColour ? 16 : 12);
        if (withRadiusAndColour) {
            const std::uint8_t c[4] = {static_cast<std::uint8_t>(i), 100, 200, 255};
            std::memcpy(p + 16, c, 4);
        }
    }
    data::mmpld::Frame frame;
    frame.lists.push_back(std::move(list));
    data::mmpld::write(path, {frame});
}

} // namespace

// Peak resident memory of this process so far, in bytes.
double peakRssBytes() { return peakResidentBytes(); }

// --data SPEC --positions P: the build on 1 thread and on `threads`, then a frame; peak memory.
int buildAndPeak(const std::string& spec, data::PositionStorage storage, unsigned threads, int runs) {
    auto load = [&] {
        auto opened = data::openSource(spec);
        if (auto* e = std::get_if<data::DataError>(&opened)) throw *e;
        data::LoadOptions options;
        options.keepKeys = true;  // as the server loads: ids (or places) for picking
        auto loaded = data::loadFrame(*std::get<std::unique_ptr<data::ParticleSource>>(opened), 0, options);
        if (auto* e = std::get_if<data::DataError>(&loaded)) throw *e;
        data::ParticleSet set = std::move(std::get<data::ParticleSet>(loaded));
        data::keepPlacesAsKeys(set);
        return set;
    };
    using Clock = std::chrono::steady_clock;
    // The renderer first, its shaders compiled by a frame of a small set (llvmpipe compiles a
    // program's variants at its first draws): the compiler's memory is then not added to the set's.
    gl::FrameRenderer renderer;
    {
        gl::Scene warmUp(data::generateSynthetic({"crack", 20000, 1, 2.0}));
        const protocol::Camera c = protocol::namedView(protocol::ViewName::Iso, warmUp.bounds(), 1.0);
        for (int f = 0; f < 2; ++f) renderer.render(warmUp, c, 1024, 1024, gl::FrameSettings{});
        std::fprintf(stderr, "peak RSS after a warm-up frame: %.0f MB\n", peakRssBytes() / 1e6);
    }
    // Alternately on 1 thread and on `threads`, `runs` times each: the machine drifts.
    std::vector<double> seconds[2];
    std::unique_ptr<gl::Scene> scene;
    const unsigned counts[2] = {1, threads};
    for (int run = 0; run < 2 * runs; ++run) {
        scene.reset();
        data::ParticleSet set = load();
        const glm::ivec3 grid = data::GridSpec{}.resolve(set.centreBounds());
        const auto t0 = Clock::now();
        scene = std::make_unique<gl::Scene>(std::move(set), grid, storage, counts[run % 2], false);
        glFinish();
        seconds[run % 2].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
        std::fprintf(stderr, "built on %u thread%s in %.2f s\n", counts[run % 2], counts[run % 2] == 1 ? "" : "s", seconds[run % 2].back());
    }
    const double one = tools::median(seconds[0]), many = tools::median(seconds[1]);
    std::printf("build     grid and upload of %zu particles (%s), medians of %d: 1 thread %.2f s, %u threads %.2f s: %.2fx\n", scene->particles().size(),
                std::string(data::positionStorageName(storage)).c_str(), runs, one, threads, many, many > 0 ? one / many : 0.0);
    std::fprintf(stderr, "peak RSS after the builds: %.0f MB\n", peakRssBytes() / 1e6);
    const protocol::Camera camera = protocol::namedView(protocol::ViewName::Iso, scene->bounds(), 1.0);
    const gl::FrameStats stats = renderer.render(*scene, camera, 1024, 1024, gl::FrameSettings{});
    const double host = static_cast<double>(scene->hostBytes()), gpu = static_cast<double>(scene->gpuBytes()), peak = peakRssBytes();
    std::printf("frame     iso, 1024 x 1024: %.0f ms, %llu glyphs drawn; frame buffers and glyph lists %.1f MB\n", stats.wallMs,
                static_cast<unsigned long long>(stats.glyphsDrawn()), static_cast<double>(renderer.gpuBytes()) / 1e6);
    std::printf("memory    peak RSS %.0f MB = the scene's host bytes %.0f MB + its GPU copy %.0f MB + %.0f MB (the budget: + 300 MB)\n", peak / 1e6, host / 1e6,
                gpu / 1e6, (peak - host - gpu) / 1e6);
    return 0;
}

namespace {

// What the memory command line says, checked.
struct MemoryArgs {
    std::size_t particles = 100000;
    int device = -1;
    unsigned threads = std::max(1u, std::thread::hardware_concurrency());
    int runs = 1;
    std::optional<data::PositionStorage> storage;
    std::string only;  // --data
};

MemoryArgs readMemoryArgs(const std::vector<std::string>& args) {
    using tools::CommandLine;
    CommandLine cl("glyphcast-bench memory", kSynopsis);
    cl.add()("particles", CommandLine::value("N"), "particles in each file written (default 100000)")
        ("data", CommandLine::value("SPEC"), "measure this data set instead")
        ("positions", CommandLine::value("float|16bit"), "with --data: time the grid build and upload, and report the peak memory")
        ("threads", CommandLine::value("N"), "threads of the timed build (default: the machine's)")
        ("runs", CommandLine::value("K"), "timed builds of each kind, alternately; the medians (default 1)")
        ("egl-device", CommandLine::value("N"), "EGL device index");
    cl.parse(args);
    MemoryArgs a;
    a.particles = static_cast<std::size_t>(cl.integer("particles", 1, 1l << 40, static_cast<long>(a.particles)));
    a.device = static_cast<int>(cl.integer("egl-device", 0, 64, a.device));
    a.only = cl.get("data", "");
    a.runs = static_cast<int>(std::clamp(cl.integer("runs", -1000000, 1000000, a.runs), 1l, 100l));
    a.threads = static_cast<unsigned>(std::max(1l, cl.integer("threads", -1000000, 1000000, a.threads)));
    if (cl.has("positions")) a.storage = cl.choice("positions", data::parsePositionStorage, data::PositionStorage::Float, "--positions must be float or 16bit");
    if (a.storage && a.only.empty()) cl.fail("--positions needs --data");
    return a;
}

// The files of every format, written into `dir`, each loaded as it is and with the options
// that change what is kept.
std::vector<Case> memoryCases(const std::filesystem::path& dir, std::size_t n) {
    auto put = [&](const std::string& name, const std::string& text) {
        std::ofstream(dir / name, std::ios::binary) << text;
        return (dir / name).string();
    };
    const std::string lmp = put("atoms.lammpstrj", lammps(n, false)), lmpR = put("radii.lammpstrj", lammps(n, true));
    const std::string xyzFile = put("mol.xyz", xyz(n)), groFile = put("water.gro", gro(n)), pdbFile = put("protein.pdb", pdb(n));
    const std::string mm = (dir / "plain.mmpld").string(), mmRC = (dir / "rich.mmpld").string();
    writeMmpld(mm, n, false);
    writeMmpld(mmRC, n, true);
    const std::string count = std::to_string(n);
    auto with = [](auto f) {
        data::LoadOptions o;
        f(o);
        return o;
    };
    return {
        {"synthetic crack (1 type)", "synthetic:crack?n=" + count, {}},
        {"synthetic ablation (2 types)", "synthetic:ablation?n=" + count, {}},
        {"synthetic random (4 types)", "synthetic:random?n=" + count, {}},
        {"LAMMPS id type x y z c_pe (2 types)", lmp, {}},
        {"  the same, colour by c_pe", lmp, with([](data::LoadOptions& o) { o.colourBy = "c_pe"; })},
        {"LAMMPS with a radius column", lmpR, {}},
        {"  the same, radius=0.5 (per-particle radii dropped)", lmpR, with([](data::LoadOptions& o) { o.radius = 0.5f; })},
        {"  the same, per-particle radii not kept", lmpR, with([](data::LoadOptions& o) { o.perParticleRadius = false; })},
        {"XYZ, 3 species", xyzFile, {}},
        {"GRO, water (2 atom names)", groFile, {}},
        {"PDB, 4 elements", pdbFile, {}},
        {"MMPLD FLOAT_XYZ, one list", mm, {}},
        {"MMPLD FLOAT_XYZR + RGBA8", mmRC, {}},
        {"  the same, per-particle colours not kept", mmRC, with([](data::LoadOptions& o) { o.perParticleColour = false; })},
    };
}

void printMemoryHeader() {
    std::printf("\n| data, load option | particles | host B/particle, float / 16-bit | GPU B/particle, float / 16-bit | largest move, radii | kept per particle |\n|---|---|---|---|---|---|\n");
}

// One row: the set of `c` as a float and as a quantized scene; `breakdown`: also every host
// array of the quantized scene, the grid included.
void measureMemory(const Case& c, bool breakdown) {
    auto opened = data::openSource(c.spec);
    if (auto* e = std::get_if<data::DataError>(&opened)) throw *e;
    data::LoadOptions options = c.options;
    options.keepKeys = true;  // as the server loads: ids (or places) for picking
    auto loaded = data::loadFrame(*std::get<std::unique_ptr<data::ParticleSource>>(opened), 0, options);
    if (auto* e = std::get_if<data::DataError>(&loaded)) throw *e;
    data::ParticleSet set = std::move(std::get<data::ParticleSet>(loaded));
    data::keepPlacesAsKeys(set);
    const double particles = static_cast<double>(std::max<std::size_t>(set.size(), 1));
    std::string kept = set.keysAreIds ? "id, position" : "place, position";
    if (!set.typeIds.empty()) kept += ", type (" + std::to_string(set.types.size()) + ")";
    if (!set.radii.empty()) kept += ", radius";
    if (!set.colours.empty()) kept += ", colour";
    if (set.attribute) kept += ", " + set.attribute->name;
    double host[2], gpu[2], moved = 0;
    const std::size_t count = set.size();
    for (int q = 0; q < 2; ++q) {
        // The float scene first, from a copy; then the set itself, quantized (one copy at a time).
        // A single timestep, as the server holds one: its keys kept, not indexed.
        gl::Scene scene(q == 0 ? data::ParticleSet(set) : std::move(set), {15, 15, 15}, q == 0 ? data::PositionStorage::Float : data::PositionStorage::Quantized16, 0,
                        false);
        const double keyBytes = scene.keys() ? static_cast<double>(scene.keys()->bytes()) : 0.0;
        host[q] = (static_cast<double>(scene.particles().hostBytes()) + keyBytes) / particles;
        gpu[q] = static_cast<double>(scene.gpuBytes()) / particles;
        if (q == 1) moved = scene.quantization().largestErrorInRadii;
        if (q == 1 && breakdown) {
            const data::ParticleSet& s = scene.particles();
            const auto per = [&](double bytes) { return bytes / particles; };
            std::printf("host, 16-bit, B/particle: positions %.2f, lattices %.2f, types %.2f, radii %.2f, colours %.2f, scalar %.2f, ids %.2f, "
                        "block boxes %.2f, cells %.3f: %.2f in all\n",
                        per(double(s.quantized.offsets.size() * sizeof(glm::u16vec3))),
                        per(double(s.quantized.boxes.size() * (sizeof(data::QuantBox) + sizeof(std::uint32_t)))), per(double(s.typeIds.size())),
                        per(double(s.radii.size() * 4)), per(double(s.colours.size() * 4)), per(s.attribute ? double(s.attribute->values.size() * 4) : 0.0), per(keyBytes),
                        per(double(scene.grid().blocks().size() * sizeof(data::BlockBox))), per(double(scene.grid().cells().size() * sizeof(data::GridCell))),
                        per(double(scene.hostBytes())));
        }
    }
    std::printf("| %s | %zu | %.2f / %.2f | %.2f / %.2f | %.1e | %s |\n", c.what.c_str(), count, host[0], host[1], gpu[0], gpu[1], moved, kept.c_str());
    std::fflush(stdout);
}

} // namespace

int memory(const std::vector<std::string>& args) {
    const MemoryArgs a = readMemoryArgs(args);
    gl::EglContext context(gl::EglOptions{a.device, false});
    if (a.storage) {
        std::printf("glyphcast-bench memory: %s, %s\n", a.only.c_str(), context.renderer().c_str());
        return buildAndPeak(a.only, *a.storage, a.threads, a.runs);
    }
    if (!a.only.empty()) {
        std::printf("glyphcast-bench memory: %s, %s\n", a.only.c_str(), context.renderer().c_str());
        printMemoryHeader();
        measureMemory({a.only, a.only, {}}, true);
        return 0;
    }
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("glyphcast-memory-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::vector<Case> cases = memoryCases(dir, a.particles);
    std::printf("glyphcast-bench memory: %zu particles per file, %s\n", a.particles, context.renderer().c_str());
    printMemoryHeader();
    for (const Case& c : cases) measureMemory(c, false);
    std::printf("\nHost: the particle arrays (for 16-bit with the lattices, 28 B a block of at most 128 particles). The grid\n"
                "adds 24 B a block and 72 B a cell (243 KB at 15^3). A cell of fewer than 128 particles is still a block, so\n"
                "small sets pay more a particle for lattices and block boxes; at 1e7 particles and more they cost 0.4 B.\n");
    std::filesystem::remove_all(dir);
    return 0;
}

} // namespace glyphcast::tools