// glyphcast-bench: measured benchmarks. `table8` reproduces Table 8 of Grottel et al. (EuroVis
// 2010; docs/RENDERING.md) on the synthetic analogues of its data sets D1-D5; `accuracy`
// (AccuracyBench.cpp) sets each speed knob's frame time against its image error. See --help.

#include "server/tools/Bench.h"
#include "server/tools/CommandLine.h"
#include "server/tools/HugePages.h"
#include "server/tools/FrameStatsReport.h"
#include "server/tools/Median.h"

#include "renderer/data/DataError.h"
#include "renderer/data/Synthetic.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/GlError.h"
#include "protocol/CameraJson.h"
#include "renderer/gl/Scene.h"

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using namespace glyphcast;

constexpr const char* kUsage = R"(usage: glyphcast-bench table8 [options]     (the culling paper's Table 8; table8 --help)
       glyphcast-bench accuracy [options]   (speed knobs against image error; accuracy --help)
       glyphcast-bench memory [options]     (bytes per particle for every loader and option; memory --help)
       glyphcast-bench trajectory [options] (writes a synthetic trajectory to play; trajectory --help)
       glyphcast-bench timesteps [options]  (culling carried across timesteps against cold; timesteps --help)
       glyphcast-bench interact [options]   (a pick and a highlight against a frame, through the service; interact --help)
)";

constexpr const char* kTable8Synopsis = R"(usage: glyphcast-bench table8 [options]

Table 8 of Grottel et al.'s culling paper on glyphcast's synthetic analogues of D1-D5: for each
data set and view (S-Best, S-Worst: large ray-cast spheres; P-Best, P-Worst: sub-pixel splats;
Best/Worst: the direction with the fewest/most cells visible), the median fps of culling none,
cell, vertex, both, both without caching, and the oracle (only the glyphs that own a pixel,
found with an id pass after an exact frame), with the cells visible and glyphs drawn by both.
Then "both" with a moving camera: an orbit from the row's view about the view's up axis through
its target, 20 frames at 1 and at 5 degrees a frame, median frame time and glyphs drawn of frames
3-20 (the first two are not counted), beside the still camera's and beside each orbit camera
held still (rendered twice, the second timed: what the view costs without the motion).)";

struct DataSetSpec {
    const char* name;
    const char* kind;
    double count;
    double aspect;
    const char* description;
};

// Table 7 of the excerpt; D3 is D2 ten times wider, as in the paper.
constexpr DataSetSpec kDataSets[] = {
    {"D1", "ablation", 107391, 2.0, "small laser ablation"},
    {"D2", "crack", 4456963, 2.0, "small crack propagation"},
    {"D3", "crack", 44569630, 20.0, "large crack propagation"},
    {"D4", "ablation", 48000000, 2.0, "large laser ablation"},
    {"D5", "random", 100000000, 2.0, "artificial test data"},
};

struct Measurement {
    double medianMs = 0.0;
    double fps = 0.0;
    double medianGlyphs = 0.0;  // glyphs drawn, median of the timed frames
    double medianCellsPercent = 0.0;
    gl::FrameStats last;
};

struct Row {
    std::string set, view;
    std::uint64_t particles = 0;
    protocol::Camera camera;
    Measurement none, cell, vertex, both, uncached, oracle;
    Measurement orbit1, orbit5;  // "both" on 1- and 5-degree orbits from the row's camera
    Measurement held1, held5;    // each of those orbits' cameras held still (rendered twice, the second timed)
    Measurement cpu, cpuOrbit1;  // the CPU renderer (docs/RENDERING.md), the camera held and on the 1-degree orbit
};

struct OrbitMeasurement {
    Measurement moving, held;
};

constexpr int kUncountedOrbitFrames = 2;

using tools::median;

// The distance at which a glyph of radius r at the view's target spans `px` pixels.
double distanceForGlyphSize(double r, int height, double fovY, double px) {
    return r * height / (px * std::tan(glm::radians(fovY) * 0.5));
}

// Distance from the centre of the box to its surface along the view axis of `c`.
double surfaceDistance(const protocol::Camera& c, const protocol::Box3& box) {
    const glm::dvec3 dir = glm::normalize(c.eye - c.target);
    const glm::dvec3 half = box.size() * 0.5;
    double surface = 1e300;
    for (int a = 0; a < 3; ++a)
        if (std::abs(dir[a]) > 1e-9) surface = std::min(surface, half[a] / std::abs(dir[a]));
    return surface;
}

// The camera of a named view moved along its axis so the eye is `distance` from the centre.
protocol::Camera atDistance(protocol::Camera c, double distance) {
    const glm::dvec3 dir = glm::normalize(c.eye - c.target);
    c.eye = c.target + dir * distance;
    return c;
}

Measurement fromFrames(const std::vector<gl::FrameStats>& frames) {
    Measurement m;
    std::vector<double> times, glyphs, cells;
    for (const gl::FrameStats& f : frames) {
        times.push_back(f.wallMs);
        glyphs.push_back(static_cast<double>(f.glyphsDrawn()));
        cells.push_back(f.cellsVisiblePercent());
    }
    m.medianMs = median(times);
    m.fps = m.medianMs > 0 ? 1000.0 / m.medianMs : 0.0;
    m.medianGlyphs = median(glyphs);
    m.medianCellsPercent = median(cells);
    if (!frames.empty()) m.last = frames.back();
    return m;
}

// A camera turning `degrees` a frame about its up axis through its target, from `cam`; and,
// beside it, each of its cameras held still: an orbit sees more of some data than its first
// camera does (a slab seen end-on shows its long faces once it turns), so the fair question,
// whether culling holds while the camera moves, compares each frame with its own camera held.
OrbitMeasurement measureOrbit(gl::Scene& scene, const protocol::Camera& cam, int size, const gl::FrameSettings& s, int frames, double degrees,
                              protocol::RendererKind engine = protocol::RendererKind::Gl) {
    gl::FrameRenderer moving(engine), held(engine);
    std::vector<gl::FrameStats> timed, still;
    for (int f = 0; f < frames; ++f) {
        const protocol::Camera c = protocol::orbit(cam, glm::radians(degrees * f), 0.0);
        const gl::FrameStats stats = moving.render(scene, c, size, size, s);
        if (f < kUncountedOrbitFrames) continue;
        timed.push_back(stats);
        held.render(scene, c, size, size, s);
        still.push_back(held.render(scene, c, size, size, s));
    }
    return {fromFrames(timed), fromFrames(still)};
}

Measurement measure(gl::Scene& scene, const protocol::Camera& cam, int size, const gl::FrameSettings& s, int frames, bool oracle,
                    protocol::RendererKind engine = protocol::RendererKind::Gl) {
    gl::FrameRenderer r(engine);
    std::vector<gl::FrameStats> timed;
    for (int f = 0; f < frames + 2; ++f) {
        const gl::FrameStats stats = r.render(scene, cam, size, size, s);
        if (f >= 2) timed.push_back(stats);
    }
    Measurement m = fromFrames(timed);
    if (oracle) {
        timed.clear();
        for (int f = 0; f < frames; ++f) {
            r.render(scene, cam, size, size, s);  // exact frame: its owners are the oracle's glyphs
            timed.push_back(r.renderOwners(s));
        }
        m = fromFrames(timed);
    }
    return m;
}

void writeMeasurement(std::ostream& out, const char* name, const Measurement& m, bool last) {
    out << "      \"" << name << "\": {\"median_ms\": " << m.medianMs << ", \"fps\": " << m.fps << ", \"median_glyphs_drawn\": " << m.medianGlyphs
        << ", \"median_cells_visible_percent\": " << m.medianCellsPercent << ", \"last_frame\": ";
    tools::writeFrameStatsJson(out, m.last);
    out << "}" << (last ? "\n" : ",\n");
}

// What table8's command line says, checked.
struct Table8Args {
    double scale = 0.01;
    int size = 1024, frames = 5, device = -1, orbitFrames = 20;
    std::string jsonPath, sets = "D1,D2,D3,D4,D5", views = "S-Best,S-Worst,P-Best,P-Worst";
    gl::FrameSettings base;
    data::GridSpec grid;
};

Table8Args readTable8Args(const std::vector<std::string>& args) {
    tools::CommandLine cl("glyphcast-bench table8", kTable8Synopsis);
    using tools::CommandLine;
    cl.add()("scale", CommandLine::value("S"), "particle counts as a fraction of the paper's (default 0.01; 1 = the paper's)")
        ("size", CommandLine::value("N"), "image N x N (default 1024)")
        ("frames", CommandLine::value("K"), "timed frames per cell after 2 warm-up frames; fps from the median (default 5)")
        ("sets", CommandLine::value("LIST"), "comma-separated subset of D1,D2,D3,D4,D5 (default all)")
        ("views", CommandLine::value("LIST"), "comma-separated subset of S-Best,S-Worst,P-Best,P-Worst (default all)")
        ("cell-test", CommandLine::value("M"), "hzb | queries (default hzb)")
        ("grid", CommandLine::value("G"), "N, NxMxK or auto (about 15^3 cells shaped to each data set); default 15")
        ("hole-fill", CommandLine::value("MODE"), "runners-up | owner-blocks | off (docs/RENDERING.md, \"A moving camera\")")
        ("orbit-frames", CommandLine::value("K"), "frames of each orbit, the first two not counted (default 20; 0: no orbits)")
        ("json", CommandLine::value("FILE"), "also write every cell of the table as JSON")
        ("egl-device", CommandLine::value("N"), "EGL device index");
    cl.parse(args);
    Table8Args a;
    a.scale = cl.number("scale", 0, 1e9, a.scale);
    a.size = static_cast<int>(cl.integer("size", 0, 1 << 20, a.size));
    a.frames = static_cast<int>(cl.integer("frames", 0, 1 << 20, a.frames));
    a.orbitFrames = static_cast<int>(cl.integer("orbit-frames", 0, 1 << 20, a.orbitFrames));
    if (!(a.scale > 0 && a.scale <= 4) || a.size < 16 || a.size > 8192 || a.frames < 1 || a.frames > 1000 ||
        (a.orbitFrames != 0 && (a.orbitFrames <= kUncountedOrbitFrames || a.orbitFrames > 1000)))
        cl.fail("--scale must be in (0, 4], --size 16..8192, --frames 1..1000, --orbit-frames 0 or 3..1000");
    a.sets = cl.get("sets", a.sets);
    a.views = cl.get("views", a.views);
    a.jsonPath = cl.get("json", "");
    a.device = static_cast<int>(cl.integer("egl-device", 0, 64, a.device));
    a.base.holeFill = cl.choice("hole-fill", gl::parseHoleFillMode, a.base.holeFill, "--hole-fill must be runners-up, owner-blocks or off");
    a.grid = cl.choice("grid", data::parseGridSpec, a.grid, "--grid needs N, NxMxK with 1..1024 cells per axis, or auto");
    a.base.cellTest = cl.choice("cell-test", protocol::parseCellTestMethod, a.base.cellTest, "--cell-test must be hzb or queries");
    return a;
}

// The best and worst of the named views for `kind` (S: glyphs of ~8 px at the data's near
// surface, closer than the fitted view only; P: ~0.5 px, farther only), by the share of cells
// "both" leaves visible.
std::pair<protocol::Camera, protocol::Camera> bestAndWorstViews(gl::Scene& scene, char kind, const Table8Args& a) {
    struct Candidate {
        protocol::Camera camera;
        double percent;
    };
    const float radius = scene.particles().types.front().radius;
    std::vector<Candidate> candidates;
    for (protocol::ViewName v : {protocol::ViewName::Front, protocol::ViewName::Back, protocol::ViewName::Side, protocol::ViewName::Top, protocol::ViewName::Iso}) {
        protocol::Camera c = protocol::namedView(v, scene.bounds(), 1.0);
        const double fitted = glm::length(c.eye - c.target);
        const double surface = surfaceDistance(c, scene.bounds());
        const double wanted = kind == 'S' ? std::min(fitted, surface + distanceForGlyphSize(radius, a.size, c.fovYDegrees, 8.0))
                                          : std::max(fitted, surface + distanceForGlyphSize(radius, a.size, c.fovYDegrees, 0.5));
        c = atDistance(c, wanted);
        gl::FrameRenderer probe;
        gl::FrameStats s;
        for (int f = 0; f < 3; ++f) s = probe.render(scene, c, a.size, a.size, a.base);
        candidates.push_back({c, s.cellsVisiblePercent()});
    }
    auto byPercent = [](const Candidate& x, const Candidate& y) { return x.percent < y.percent; };
    return {std::min_element(candidates.begin(), candidates.end(), byPercent)->camera,
            std::max_element(candidates.begin(), candidates.end(), byPercent)->camera};
}

// Every column of one row: the culling modes, the oracle, and the orbits.
Row measureRow(gl::Scene& scene, const DataSetSpec& d, std::uint64_t count, const std::string& view, const protocol::Camera& camera, const Table8Args& a) {
    Row row;
    row.set = d.name;
    row.view = view;
    row.particles = count;
    row.camera = camera;
    gl::FrameSettings s = a.base;
    s.culling = protocol::CullingMode::None;
    row.none = measure(scene, camera, a.size, s, a.frames, false);
    row.oracle = measure(scene, camera, a.size, s, a.frames, true);
    s.culling = protocol::CullingMode::Cell;
    row.cell = measure(scene, camera, a.size, s, a.frames, false);
    s.culling = protocol::CullingMode::Vertex;
    row.vertex = measure(scene, camera, a.size, s, a.frames, false);
    s.culling = protocol::CullingMode::Both;
    row.both = measure(scene, camera, a.size, s, a.frames, false);
    s.caching = false;
    row.uncached = measure(scene, camera, a.size, s, a.frames, false);
    s.caching = true;
    row.cpu = measure(scene, camera, a.size, s, a.frames, false, protocol::RendererKind::Cpu);
    if (a.orbitFrames > 0) {
        OrbitMeasurement o = measureOrbit(scene, camera, a.size, s, a.orbitFrames, 1.0);
        row.orbit1 = o.moving;
        row.held1 = o.held;
        o = measureOrbit(scene, camera, a.size, s, a.orbitFrames, 5.0);
        row.orbit5 = o.moving;
        row.held5 = o.held;
        row.cpuOrbit1 = measureOrbit(scene, camera, a.size, s, a.orbitFrames, 1.0, protocol::RendererKind::Cpu).moving;
    }
    std::fprintf(stderr, "  %s %s: none %.2f fps, both %.2f fps, oracle %.2f fps; orbits %.1f / %.1f ms a frame (still %.1f)\n", row.set.c_str(),
                 row.view.c_str(), row.none.fps, row.both.fps, row.oracle.fps, row.orbit1.medianMs, row.orbit5.medianMs, row.both.medianMs);
    return row;
}

void printTable8(const std::vector<Row>& rows, const Table8Args& a) {
    std::printf("\n| data | particles | view | none | cell | vertex | both | both, no caching | oracle | cells visible %% | glyphs drawn | both / none | both ms / oracle ms "
                "| cpu renderer | cpu / both |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Row& r : rows)
        std::printf("| %s | %llu | %s | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %llu | %.1fx | %.2f | %.2f | %.2fx |\n", r.set.c_str(),
                    static_cast<unsigned long long>(r.particles), r.view.c_str(), r.none.fps, r.cell.fps, r.vertex.fps, r.both.fps, r.uncached.fps,
                    r.oracle.fps, r.both.last.cellsVisiblePercent(), static_cast<unsigned long long>(r.both.last.glyphsDrawn()),
                    r.none.medianMs / r.both.medianMs, r.both.medianMs / r.oracle.medianMs, r.cpu.fps, r.both.medianMs / r.cpu.medianMs);
    std::printf("\nfps = 1000 / median frame wall time over %d frames after 2 warm-up frames. oracle: %s cpu renderer: the CPU ray caster, which culls "
                "nothing (docs/RENDERING.md, \"The CPU renderer\").\n",
                a.frames, "a frame of only the glyphs owning a pixel of the exact image.");
    if (a.orbitFrames == 0) return;
    std::printf("\nA moving camera (both): orbits of %d frames about the view's up axis, medians of frames %d-%d, beside the still camera.\n\n", a.orbitFrames,
                kUncountedOrbitFrames + 1, a.orbitFrames);
    std::printf("\"still\": the row's camera held still; \"held\": each orbit camera held still (the median of those frames).\n\n");
    std::printf("| data | view | still ms | still glyphs | 1 deg ms | 1 deg glyphs | 1 deg / still ms | 1 deg / still glyphs | 1 deg / held ms | 1 deg / held glyphs "
                "| 5 deg ms | 5 deg glyphs | 5 deg / still ms | 5 deg / still glyphs | 5 deg / held ms | 5 deg / held glyphs | cells visible %% still / 1 / 5 deg "
                "| cpu renderer 1 deg ms | 1 deg ms, both / cpu |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    auto ratio = [](double x, double y) { return y > 0 ? x / y : 0.0; };
    for (const Row& r : rows)
        std::printf("| %s | %s | %.1f | %.0f | %.1f | %.0f | %.2f | %.2f | %.2f | %.2f | %.1f | %.0f | %.2f | %.2f | %.2f | %.2f | %.1f / %.1f / %.1f | %.1f | %.2fx |\n",
                    r.set.c_str(), r.view.c_str(), r.both.medianMs, r.both.medianGlyphs, r.orbit1.medianMs, r.orbit1.medianGlyphs,
                    ratio(r.orbit1.medianMs, r.both.medianMs), ratio(r.orbit1.medianGlyphs, r.both.medianGlyphs), ratio(r.orbit1.medianMs, r.held1.medianMs),
                    ratio(r.orbit1.medianGlyphs, r.held1.medianGlyphs), r.orbit5.medianMs, r.orbit5.medianGlyphs, ratio(r.orbit5.medianMs, r.both.medianMs),
                    ratio(r.orbit5.medianGlyphs, r.both.medianGlyphs), ratio(r.orbit5.medianMs, r.held5.medianMs),
                    ratio(r.orbit5.medianGlyphs, r.held5.medianGlyphs), r.both.medianCellsPercent, r.orbit1.medianCellsPercent, r.orbit5.medianCellsPercent,
                    r.cpuOrbit1.medianMs, ratio(r.orbit1.medianMs, r.cpuOrbit1.medianMs));
}

void writeTable8Json(const std::vector<Row>& rows, const Table8Args& a, const std::string& renderer) {
    std::ofstream out(a.jsonPath);
    out << "{\n  \"renderer\": \"" << renderer << "\",\n  \"size\": " << a.size << ",\n  \"scale\": " << a.scale << ",\n  \"frames\": " << a.frames
        << ",\n  \"cell_test\": \"" << protocol::cellTestMethodName(a.base.cellTest) << "\",\n  \"hole_fill\": \"" << gl::holeFillModeName(a.base.holeFill)
        << "\",\n  \"orbit_frames\": " << a.orbitFrames << ",\n  \"orbit_frames_not_counted\": " << kUncountedOrbitFrames << ",\n  \"rows\": [\n";
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const Row& r = rows[i];
        out << "    {\"set\": \"" << r.set << "\", \"view\": \"" << r.view << "\", \"particles\": " << r.particles << ", \"camera\": " << protocol::cameraToJson(r.camera)
            << ",\n";
        writeMeasurement(out, "none", r.none, false);
        writeMeasurement(out, "cell", r.cell, false);
        writeMeasurement(out, "vertex", r.vertex, false);
        writeMeasurement(out, "both", r.both, false);
        writeMeasurement(out, "both_no_caching", r.uncached, false);
        writeMeasurement(out, "oracle", r.oracle, false);
        writeMeasurement(out, "cpu", r.cpu, a.orbitFrames == 0);
        if (a.orbitFrames > 0) {
            writeMeasurement(out, "both_orbit_1deg", r.orbit1, false);
            writeMeasurement(out, "both_orbit_1deg_held", r.held1, false);
            writeMeasurement(out, "both_orbit_5deg", r.orbit5, false);
            writeMeasurement(out, "both_orbit_5deg_held", r.held5, false);
            writeMeasurement(out, "cpu_orbit_1deg", r.cpuOrbit1, true);
        }
        out << "    }" << (i + 1 < rows.size() ? ",\n" : "\n");
    }
    out << "  ]\n}\n";
    std::printf("wrote %s\n", a.jsonPath.c_str());
}

int table8(const std::vector<std::string>& args) {
    const Table8Args a = readTable8Args(args);
    gl::EglContext context(gl::EglOptions{a.device, false});
    std::printf("glyphcast-bench table8: %s (%s), %dx%d, scale %g, %d timed frames, cell test %s, grid %s\n", context.renderer().c_str(),
                context.platform().c_str(), a.size, a.size, a.scale, a.frames, std::string(protocol::cellTestMethodName(a.base.cellTest)).c_str(),
                a.grid.describe().c_str());
    std::vector<Row> rows;
    for (const DataSetSpec& d : kDataSets) {
        if (a.sets.find(d.name) == std::string::npos) continue;
        const auto count = static_cast<std::uint64_t>(std::max(1.0, std::round(d.count * a.scale)));
        const auto t0 = std::chrono::steady_clock::now();
        data::ParticleSet set = data::generateSynthetic({d.kind, count, 1, d.aspect});
        const glm::ivec3 resolution = a.grid.resolve(set.centreBounds());
        gl::Scene scene(std::move(set), resolution);
        std::fprintf(stderr, "%s: %llu particles (%s), grid %dx%dx%d, prepared in %.1f s\n", d.name, static_cast<unsigned long long>(count), d.kind,
                     resolution.x, resolution.y, resolution.z, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        for (const char kind : {'S', 'P'}) {
            const std::string prefix = std::string(1, kind) + "-";
            if (a.views.find(prefix) == std::string::npos) continue;
            const auto [best, worst] = bestAndWorstViews(scene, kind, a);
            if (a.views.find(prefix + "Best") != std::string::npos) rows.push_back(measureRow(scene, d, count, prefix + "Best", best, a));
            if (a.views.find(prefix + "Worst") != std::string::npos) rows.push_back(measureRow(scene, d, count, prefix + "Worst", worst, a));
        }
    }
    printTable8(rows, a);
    if (!a.jsonPath.empty()) writeTable8Json(rows, a, context.renderer());
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    glyphcast::tools::useHugePagesForMalloc(argv);
    std::vector<std::string> args(argv + 1, argv + argc);
    if (args.empty() || args[0] == "--help" || args[0] == "-h") {
        std::fputs(kUsage, args.empty() ? stderr : stdout);
        return args.empty() ? 2 : 0;
    }
    try {
        if (args[0] == "table8") return table8({args.begin() + 1, args.end()});
        if (args[0] == "accuracy") return tools::accuracy({args.begin() + 1, args.end()});
        if (args[0] == "memory") return tools::memory({args.begin() + 1, args.end()});
        if (args[0] == "trajectory") return tools::trajectory({args.begin() + 1, args.end()});
        if (args[0] == "timesteps") return tools::timesteps({args.begin() + 1, args.end()});
        if (args[0] == "interact") return tools::interact({args.begin() + 1, args.end()});
    } catch (const gl::GlError& e) {
        std::fprintf(stderr, "glyphcast-bench: %s\n", e.what());
        return 1;
    } catch (const data::DataError& e) {
        std::fprintf(stderr, "glyphcast-bench: %s\n", e.what());
        return 1;
    }
    std::fprintf(stderr, "glyphcast-bench: unknown benchmark %s\n%s", args[0].c_str(), kUsage);
    return 2;
}
