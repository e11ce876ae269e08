// glyphcast-render: one still of a data set, or the frames of a camera path, offline. See --help.

#include "server/tools/CommandLine.h"
#include "server/tools/HugePages.h"
#include "server/tools/PeakMemory.h"
#include "server/tools/RenderPath.h"
#include "server/tools/Median.h"
#include "protocol/CameraJson.h"
#include "protocol/CameraPath.h"
#include "protocol/Clip.h"
#include "renderer/view/ShadingModel.h"
#include "renderer/view/ViewParams.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/GlError.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/Scene.h"
#include "server/encode/ImageFile.h"
#include "renderer/dist/Launch.h"
#ifdef GLYPHCAST_HAVE_MPI
#include "renderer/dist/Partition.h"
#include "renderer/dist/RankRenderer.h"
#include "renderer/dist/Ranks.h"
#endif

#include <boost/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using namespace glyphcast;
using glyphcast::tools::CommandLine;
using Clock = std::chrono::steady_clock;

constexpr const char* kSynopsis = R"(usage: glyphcast-render --data SPEC --out FILE [options]

Renders one still of a particle data set as ray-cast spheres, headless (EGL), or with --path
the frames of a camera path.)";

// The options, as --help lists them.
CommandLine makeCommandLine() {
    CommandLine cl("glyphcast-render", kSynopsis);
    cl.add()("data", CommandLine::value("SPEC"),
             "a file (MMPLD, LAMMPS dump, XYZ/extended XYZ, GRO, PDB, DCD, H5MD, AMBER NetCDF; text plain, gzip or zstd; recognised by content) or synthetic:crack | synthetic:ablation | "
             "synthetic:random | synthetic:fcc, with parameters after '?': n=, seed=, aspect= (synthetic); frame=, radius=, colour=, "
             "format=, topology= (a DCD's PDB or GRO), group= (an H5MD particle group) (files)")
        ("out", CommandLine::value("FILE"), ".png, .jpg or .exr (EXR adds a Z channel of view distances)")
        ("size", CommandLine::value("WxH"), "image size in pixels (default 1024x1024)")
        ("view", CommandLine::value("NAME"), "front | back | top | side | iso (default front)")
        ("camera", CommandLine::value("JSON|@FILE"), R"({"eye":[x,y,z],"target":[x,y,z],"up":[x,y,z],"fov":deg} instead of --view)")
        ("fov", CommandLine::value("DEG"), "vertical field of view for --view (default 30)")
        ("frame", CommandLine::value("N"), "timestep / frame index (default 0)")
        ("colour-by", CommandLine::value("NAME"), "colour by a scalar column (see the loader's columns), through --colour-map")
        ("color-by", CommandLine::value("NAME"), "the same as --colour-by")
        ("colour-map", CommandLine::value("MAP"), "viridis (default) | coolwarm | categorical, for --colour-by")
        ("colour-range", CommandLine::value("LO,HI"), "the values the map spans (default: the column's own range in the frame)")
        ("hide-types", CommandLine::value("A,B,..."), "type names not drawn (neither glyphs nor occluders: what they cover shows)")
        ("outline", CommandLine::flag(), "the simulation cell's edges (the file's cell, else the data's bounds)")
        ("ao", CommandLine::flag(), "ambient occlusion in shading (screen-space: crevices darken)")
        ("ao-radius", CommandLine::value("R"), "the occlusion's reach in world units (default: 2 typical radii of the data)")
        ("look", CommandLine::value("JSON"), "how the types are drawn, as the API takes it: '{\"radiusScale\": 0.5, \"radii\": \"covalent\", \"styles\": [{\"name\": \"O\", \"colour\": \"#ff2020\"}]}'")
        ("radius-scale", CommandLine::value("S"), "every radius times S (0.01..100; with --look, its radiusScale)")
        ("clip", CommandLine::value("JSON"),
         "the view's clip, as the API takes it: '{\"slab\": {\"axis\": \"x\", \"range\": [LO, HI]}, \"plane\": {\"normal\": [X, Y, Z], \"offset\": D}, \"cap\": true}'")
        ("radius", CommandLine::value("R"), "one radius for every particle type")
        ("splat-threshold", CommandLine::value("PX"), "glyphs smaller than this many pixels are drawn as one-pixel splats (0.5)")
        ("background", CommandLine::value("R,G,B"), "background colour in 0..1 (default 0.08,0.09,0.11)")
        ("quality", CommandLine::value("Q"), "JPEG quality 1..100 (default 92)")
        ("renderer", CommandLine::value("auto|gl|cpu"),
         "the engine (default auto: cpu where the EGL device is a software rasteriser such as llvmpipe, gl on a GPU): the GL path with "
         "occlusion culling, or the CPU ray caster (docs/RENDERING.md, \"The CPU renderer\"); the picture is the same")
        ("cpu-threads", CommandLine::value("N"), "threads the CPU renderer casts rays on (default 0: every core)")
        ("culling", CommandLine::value("MODE"), "none | cell | vertex | both (default both); the image is the same")
        ("cell-test", CommandLine::value("METHOD"),
         "hzb | queries: cell boxes against the HZB in one compute dispatch, or one hardware occlusion query each (default hzb)")
        ("hole-fill", CommandLine::value("MODE"),
         "runners-up | owner-blocks | off: what fills the gaps last frame's owners leave after a camera move before anything is tested "
         "(default runners-up; docs/RENDERING.md, \"A moving camera\"); the image is the same")
        ("one-round", CommandLine::flag(), "no second culling round when the first lets many glyphs through")
        ("no-pixel-test", CommandLine::flag(),
         "what the culling pass lets through is drawn without being tested again pixel by pixel (docs/RENDERING.md); the image is the same")
        ("grid", CommandLine::value("N|NxMxK|auto"),
         "culling grid resolution (default 15); auto: about 15^3 cells, shaped to the data so cells are near cubes")
        ("positions", CommandLine::value("float|16bit"),
         "how positions are held (default float): 16bit stores 16-bit offsets on a lattice per block of 128 particles (6 B instead of "
         "12, the largest move is printed; docs/ACCURACY.md)")
        ("path", CommandLine::value("FILE.json"),
         "render a camera path (docs/PROTOCOL.md, \"Camera paths\") instead of one still: --out then needs a frame number pattern, e.g. "
         "frames/%05d.png")
        ("fps", CommandLine::value("N"), "frames per second of path time (default 24), or")
        ("path-frames", CommandLine::value("K"), "exactly K frames along the path")
        ("stats-json", CommandLine::value("FILE"),
         "with --path: every frame's statistics (cells visible, owners, glyphs drawn, culled by cell and HZB, frame ms, GPU stages) as a "
         "JSON array")
        ("frames", CommandLine::value("K"),
         "render K frames and report the last, and the median time of frames 2-K (the first frame has no owners from a previous one)")
        ("splats", CommandLine::value("MODE"),
         "auto | raster | compute | points: how splats reach the G-buffer (default auto: computed on a CPU rasteriser when a pass draws many, else quads; points: "
         "GL_POINTS, for comparison); the image is the same")
        ("sync-stages", CommandLine::flag(),
         "finish each stage before the next, so the per-stage GPU times are honest on llvmpipe (whose rasteriser runs behind); slower")
        ("egl-device", CommandLine::value("N"), "EGL device index (default: the first hardware device, else software)")
        ("shared-occluders", CommandLine::flag(),
         "under mpirun: the ranks share a coarse depth image of their pre-pass and cull what the others hide (default: plain sort-last, each "
         "rank culling by its own glyphs; docs/DISTRIBUTED.md); the image is the same")
        ("whole-timesteps", CommandLine::flag(),
         "under mpirun: every rank reads the whole timestep and keeps its share of the rows (default: each reads only its share where the "
         "format allows; for comparison, the image is the same)")
        ("list-devices", CommandLine::flag(), "print the EGL devices and exit");
    return cl;
}

CommandLine& commandLine() {
    static CommandLine cl = makeCommandLine();
    return cl;
}

[[noreturn]] void usageError(const std::string& message) { commandLine().fail(message); }

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

std::string readTextFile(const std::string& path) {
    std::ifstream in(path);
    if (!in) usageError("cannot read " + path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// Everything the command line says, checked.
struct RenderArgs {
    std::string dataSpec, outPath, cameraArg, viewArg = "front", colourBy;
    std::vector<std::string> hiddenTypes;
    int width = 1024, height = 1024, quality = 92, device = -1;
    std::size_t frame = 0;
    double fov = 30.0, splat = view::shading::kDefaultSplatThresholdPx;
    std::optional<float> radius;
    glm::vec4 background{0.08f, 0.09f, 0.11f, 1.0f};
    gl::FrameSettings frameSettings;
    data::GridSpec gridSpec;
    data::PositionStorage positions = data::PositionStorage::Float;
    protocol::RendererKind renderer = protocol::RendererKind::Auto;
    unsigned cpuThreads = 0;
    int frames = 1;
    std::string pathArg, statsJson;
    double pathFps = 24.0;
    std::size_t pathFrames = 0;
};

// An option whose value is JSON read by `read` (protocol's readClip, readTypeLook): the value,
// nothing without the option, a usage error naming it for bad JSON or what `read` refuses.
template <class Read>
auto jsonOption(const CommandLine& cl, const char* name, Read read) {
    using Value = std::variant_alternative_t<0, decltype(read(boost::json::value{}))>;
    std::optional<Value> out;
    const auto v = cl.get(name);
    if (!v) return out;
    boost::system::error_code ec;
    const boost::json::value parsed = boost::json::parse(*v, ec);
    if (ec) usageError(std::string("--") + name + " is not valid JSON: " + ec.message());
    auto result = read(parsed);
    if (auto* e = std::get_if<std::string>(&result)) usageError(std::string("--") + name + ": " + *e);
    out = std::get<Value>(std::move(result));
    return out;
}

// The options that only change how a frame is rendered (never its picture).
gl::FrameSettings readFrameSettings(const CommandLine& cl) {
    gl::FrameSettings s;
    s.culling = cl.choice("culling", protocol::parseCullingMode, s.culling, "--culling must be none, cell, vertex or both");
    s.cellTest = cl.choice("cell-test", protocol::parseCellTestMethod, s.cellTest, "--cell-test must be hzb or queries");
    s.holeFill = cl.choice("hole-fill", gl::parseHoleFillMode, s.holeFill, "--hole-fill must be runners-up, owner-blocks or off");
    if (auto v = cl.get("splats")) {
        if (*v == "auto") s.splats = gl::SplatMode::Auto;
        else if (*v == "raster") s.splats = gl::SplatMode::Raster;
        else if (*v == "compute") s.splats = gl::SplatMode::Compute;
        else if (*v == "points") s.splats = gl::SplatMode::Points;
        else usageError("--splats must be auto, raster, compute or points");
    }
    s.colourMap = cl.choice("colour-map", protocol::parseColourMap, s.colourMap, "--colour-map must be viridis, coolwarm or categorical");
    if (auto v = cl.get("colour-range")) {
        float lo = 0, hi = 0;
        char end = 0;
        if (std::sscanf(v->c_str(), "%f,%f%c", &lo, &hi, &end) != 2 || !std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
            usageError("--colour-range needs LO,HI: two finite numbers, LO <= HI");
        s.colourRange = glm::vec2(lo, hi);
    }
    if (auto clip = jsonOption(cl, "clip", protocol::readClip)) s.clip = *clip;
    if (auto look = jsonOption(cl, "look", protocol::readTypeLook)) s.look = *look;
    if (cl.has("radius-scale")) s.look.radiusScale = cl.number("radius-scale", protocol::kMinRadiusScale, protocol::kMaxRadiusScale, 1.0);
    s.ambientOcclusion = cl.has("ao") || cl.has("ao-radius");
    s.cellOutline = cl.has("outline");
    if (cl.has("ao-radius")) s.aoRadius = static_cast<float>(cl.number("ao-radius", 1e-6, 1e9, 1.0));
    s.secondRound = !cl.has("one-round");
    s.exactTest = !cl.has("no-pixel-test");
    s.syncStages = cl.has("sync-stages");
    return s;
}

RenderArgs readArgs(const CommandLine& cl) {
    RenderArgs a;
    a.dataSpec = cl.get("data", "");
    a.outPath = cl.get("out", "");
    cl.size("size", 16384, a.width, a.height);
    a.viewArg = cl.get("view", a.viewArg);
    a.cameraArg = cl.get("camera", "");
    a.fov = cl.number("fov", 1e-3, 179.0, a.fov);
    a.frame = static_cast<std::size_t>(cl.integer("frame", 0, std::numeric_limits<int>::max(), 0));
    a.colourBy = cl.get("colour-by").value_or(cl.get("color-by", ""));
    if (auto v = cl.get("hide-types"))
        for (std::size_t at = 0; at <= v->size();) {
            const std::size_t comma = std::min(v->find(',', at), v->size());
            if (comma > at) a.hiddenTypes.push_back(v->substr(at, comma - at));
            at = comma + 1;
        }
    if (cl.has("radius")) a.radius = static_cast<float>(cl.number("radius", 1e-6, 1e6, 1.0));
    a.splat = cl.number("splat-threshold", 0.0, 1e6, a.splat);
    a.quality = static_cast<int>(cl.integer("quality", 1, 100, a.quality));
    a.device = static_cast<int>(cl.integer("egl-device", -1, 1024, a.device));
    a.frameSettings = readFrameSettings(cl);
    a.gridSpec = cl.choice("grid", data::parseGridSpec, a.gridSpec, "--grid needs N, NxMxK with 1..1024 cells per axis, or auto");
    a.positions = cl.choice("positions", data::parsePositionStorage, a.positions, "--positions must be float or 16bit");
    a.renderer = cl.choice("renderer", protocol::parseRendererKind, a.renderer, "--renderer must be auto, gl or cpu");
    a.cpuThreads = static_cast<unsigned>(cl.integer("cpu-threads", 0, 256, 0));
    a.frames = static_cast<int>(cl.integer("frames", 1, 1000, 1));
    a.pathArg = cl.get("path", "");
    a.statsJson = cl.get("stats-json", "");
    a.pathFps = cl.number("fps", 1e-3, 1000.0, a.pathFps);
    a.pathFrames = static_cast<std::size_t>(cl.integer("path-frames", 1, static_cast<long>(protocol::kMaxPathFrames), 0));
    if (auto v = cl.get("background"); v && std::sscanf(v->c_str(), "%f,%f,%f", &a.background.r, &a.background.g, &a.background.b) != 3)
        usageError("--background needs R,G,B");
    if (a.dataSpec.empty()) usageError("--data is required");
    if (a.outPath.empty()) usageError("--out is required");
    if (!encode::imageFormatForPath(a.outPath)) usageError("--out must end in .png, .jpg or .exr");
    if (!a.pathArg.empty() && !tools::framePattern(a.outPath, 0)) usageError("with --path, --out needs one frame number pattern such as %05d (frames/%05d.png)");
    if (!a.pathArg.empty() && !a.cameraArg.empty()) usageError("give --path or --camera, not both");
    if (!a.statsJson.empty() && a.pathArg.empty()) usageError("--stats-json needs --path");
    return a;
}

// The settings that need the data: the splat threshold, the background, --hide-types by type index.
void completeFrameSettings(RenderArgs& a, const std::vector<data::ParticleType>& types) {
    a.frameSettings.splatThresholdPx = static_cast<float>(a.splat);
    a.frameSettings.background = glm::vec3(a.background);
    for (const std::string& name : a.hiddenTypes) {
        std::size_t k = 0;
        while (k < types.size() && types[k].name != name) ++k;
        if (k == types.size()) usageError("--hide-types: the data has no type \"" + name + "\"");
        a.frameSettings.hiddenTypes[k >> 5] |= 1u << (k & 31u);
    }
}

// The camera of a still: --camera, else the named --view of the data's bounds.
protocol::Camera chooseCamera(const RenderArgs& a, const protocol::Box3& bounds) {
    if (!a.cameraArg.empty()) {
        const std::string text = a.cameraArg[0] == '@' ? readTextFile(a.cameraArg.substr(1)) : a.cameraArg;
        auto parsed = protocol::parseCameraJson(text);
        if (auto* err = std::get_if<protocol::CameraParseError>(&parsed)) usageError("--camera: " + err->message);
        return std::get<protocol::Camera>(parsed);
    }
    const auto view = protocol::parseViewName(a.viewArg);
    if (!view) usageError("--view must be front, back, top, side or iso");
    return protocol::namedView(*view, bounds, static_cast<double>(a.width) / a.height, a.fov);
}

// The set of --data at --frame (a message printed when it does not load or is empty).
struct Loaded {
    std::unique_ptr<data::ParticleSource> source;
    data::LoadOptions options;
    data::ParticleSet set;
    std::size_t frame = 0;  // --frame, or the data spec's frame=
    double ms = 0;
};

// --data opened, with the options and frame to load it with (no set yet).
std::optional<Loaded> openData(const RenderArgs& a) {
    auto opened = data::openSource(a.dataSpec);
    if (auto* err = std::get_if<data::DataError>(&opened)) {
        std::fprintf(stderr, "glyphcast-render: %s\n", err->what());
        return std::nullopt;
    }
    Loaded l;
    l.source = std::move(std::get<std::unique_ptr<data::ParticleSource>>(opened));
    l.options.colourBy = a.colourBy;
    l.options.radius = a.radius;
    l.frame = a.frame;
    data::applySpecParams(data::parseDataSpec(a.dataSpec), l.options, l.frame);
    l.options.progress = [](std::uint64_t done, std::uint64_t total) {
        std::fprintf(stderr, "\rloading %3.0f%%", 100.0 * static_cast<double>(done) / static_cast<double>(total));
        if (done == total) std::fputc('\n', stderr);
    };
    return l;
}

std::optional<Loaded> load(const RenderArgs& a) {
    const auto t0 = Clock::now();
    std::optional<Loaded> opened = openData(a);
    if (!opened) return std::nullopt;
    Loaded& l = *opened;
    auto loaded = data::loadFrame(*l.source, l.frame, l.options);
    if (auto* err = std::get_if<data::DataError>(&loaded)) {
        std::fprintf(stderr, "glyphcast-render: %s\n", err->what());
        return std::nullopt;
    }
    l.set = std::move(std::get<data::ParticleSet>(loaded));
    l.ms = msSince(t0);
    if (l.set.size() == 0) {
        std::fprintf(stderr, "glyphcast-render: %s frame %zu holds no particles\n", l.source->name().c_str(), l.frame);
        return std::nullopt;
    }
    return opened;
}

// What a still run measured, for its report.
struct StillTimes {
    double loadMs = 0, contextMs = 0, uploadMs = 0, readMs = 0, writeMs = 0;
    std::vector<double> laterFrames;  // wall times of frames 2..K: with last frame's owners
};

struct SetFacts {
    std::size_t count = 0, typeCount = 0;
    std::uint64_t skipped = 0;
    double hostBytes = 0, gridMb = 0;
    glm::ivec3 grid{0};
};

void printStill(const RenderArgs& a, const data::ParticleSource& source, const SetFacts& set, const gl::Scene& scene, const gl::FrameRenderer& renderer,
                const gl::EglContext& context, const protocol::Camera& camera, const gl::FrameStats& stats, const StillTimes& t) {
    std::printf("data      %s (%s, frame %zu of %zu)\n", source.name().c_str(), source.format().c_str(), a.frame, source.frameCount());
    std::printf("particles %zu in %zu type%s; %.2f B/particle on the host (and the grid, %.2f MB), %.2f on the GPU", set.count, set.typeCount,
                set.typeCount == 1 ? "" : "s", set.hostBytes, set.gridMb, static_cast<double>(scene.gpuBytes()) / static_cast<double>(set.count));
    std::printf(" (with the block boxes); frame buffers and glyph lists %.1f MB", static_cast<double>(renderer.gpuBytes()) / 1e6);
    if (scene.positionStorage() == data::PositionStorage::Quantized16)
        std::printf("; 16-bit positions, largest move %.2g radii", scene.quantization().largestErrorInRadii);
    if (set.skipped) std::printf("; skipped %llu with NaN/Inf", static_cast<unsigned long long>(set.skipped));
    std::printf("\ncamera    %s\n", protocol::cameraToJson(camera).c_str());
    std::printf("gl        %s (%s), %s\n", context.renderer().c_str(), context.platform().c_str(), context.version().c_str());
    if (renderer.engine() == protocol::RendererKind::Cpu) {
        const cpu::SphereTree* tree = scene.sphereTree();
        std::printf("renderer  cpu: ray cast on %u threads, grid %dx%dx%d built in %.0f ms, tree %.2f B/particle built in %.0f ms\n", renderer.cpuThreads(),
                    set.grid.x, set.grid.y, set.grid.z, scene.gridMs(), tree ? static_cast<double>(tree->bytes()) / static_cast<double>(set.count) : 0.0,
                    tree ? tree->buildMs() : 0.0);
        std::printf("drew      %dx%d rays in %llu tiles: %llu tree nodes and %llu leaves entered, %llu spheres tested; cast %.1f ms, G-buffer upload %.1f ms, shading %.1f ms\n",
                    a.width, a.height, static_cast<unsigned long long>(stats.tiles), static_cast<unsigned long long>(stats.treeNodes),
                    static_cast<unsigned long long>(stats.treeLeaves), static_cast<unsigned long long>(stats.spheresTested),
                    stats.gpuMs[static_cast<int>(gl::Stage::Glyphs)], stats.gpuMs[static_cast<int>(gl::Stage::Upload)],
                    stats.gpuMs[static_cast<int>(gl::Stage::Shading)]);
    } else {
    std::printf("renderer  gl: grid %dx%dx%d built (and uploaded) in %.0f ms\n", set.grid.x, set.grid.y, set.grid.z, scene.gridMs());
    std::printf("culling   %s, cell test %s, grid %dx%dx%d: %zu of %zu non-empty cells visible (%.1f%%), frame %d of %d\n",
                std::string(protocol::cullingModeName(a.frameSettings.culling)).c_str(), std::string(protocol::cellTestMethodName(a.frameSettings.cellTest)).c_str(),
                set.grid.x, set.grid.y, set.grid.z, stats.cellsVisible, stats.cellsNonEmpty, stats.cellsVisiblePercent(), a.frames, a.frames);
    std::printf("drew      %llu glyphs at %dx%d: %llu last frame's owners first, then %llu ray cast and %llu splatted; culled %llu by cell, %llu by HZB (%llu in whole blocks), %llu outside the view\n",
                static_cast<unsigned long long>(stats.glyphsDrawn()), a.width, a.height, static_cast<unsigned long long>(stats.ownersDrawn),
                static_cast<unsigned long long>(stats.rayCast), static_cast<unsigned long long>(stats.splatted),
                static_cast<unsigned long long>(stats.culledByCell), static_cast<unsigned long long>(stats.culledByHzb), static_cast<unsigned long long>(stats.culledByBlock),
                static_cast<unsigned long long>(stats.culledByView));
    if (stats.fillParticles)
        std::printf("filled    %llu pixels with %llu of %llu glyphs (hole fill %s)%s\n", static_cast<unsigned long long>(stats.filledPixels),
                    static_cast<unsigned long long>(stats.fillers), static_cast<unsigned long long>(stats.fillParticles),
                    std::string(gl::holeFillModeName(a.frameSettings.holeFill)).c_str(),
                    stats.secondRound ? (", second round over " + std::to_string(stats.secondRound) + " glyphs").c_str() : "");
    std::printf("gpu       ");
    for (int i = 0; i < static_cast<int>(gl::Stage::Count); ++i)
        std::printf("%s%s %.1f", i ? ", " : "", std::string(gl::stageName(static_cast<gl::Stage>(i))).c_str(), stats.gpuMs[static_cast<std::size_t>(i)]);
    std::printf(" ms; total %.1f ms\n", stats.gpuTotalMs);
    }
    std::printf("time      load %.1f ms, context %.1f ms, grid and upload %.1f ms, frame %.1f ms, readback %.1f ms, write %.1f ms\n", t.loadMs,
                t.contextMs, t.uploadMs, stats.wallMs, t.readMs, t.writeMs);
    if (t.laterFrames.size() > 1) std::printf("frames    median of frames 2-%d: %.1f ms\n", a.frames, tools::median(t.laterFrames));
    std::printf("memory    peak resident %.0f MB (VmHWM)\n", tools::peakResidentBytes() / 1e6);
    std::printf("wrote     %s\n", a.outPath.c_str());
}

// --frames K of one camera; the last one written to --out and reported.
void renderStill(const RenderArgs& a, const data::ParticleSource& source, const SetFacts& set, gl::Scene& scene, gl::FrameRenderer& renderer, const gl::EglContext& context,
                 const protocol::Camera& camera, const encode::ImageWriteOptions& writeOptions, StillTimes& t) {
    gl::FrameStats stats;
    for (int f = 0; f < a.frames; ++f) {
        stats = renderer.render(scene, camera, a.width, a.height, a.frameSettings);
        if (f > 0) t.laterFrames.push_back(stats.wallMs);
    }
    auto t0 = Clock::now();
    const view::Image image = renderer.read(encode::imageFormatForPath(a.outPath) == protocol::ImageFormat::Exr);
    t.readMs = msSince(t0);
    t0 = Clock::now();
    encode::writeImageFile(a.outPath, image, writeOptions);
    t.writeMs = msSince(t0);
    printStill(a, source, set, scene, renderer, context, camera, stats, t);
}

// The camera path of --path, read and parsed (a usage error when it is not one).
protocol::CameraPath readPath(const std::string& file) {
    auto parsed = protocol::parseCameraPath(readTextFile(file));
    if (auto* e = std::get_if<std::string>(&parsed)) usageError("--path " + file + ": " + *e);
    return std::get<protocol::CameraPath>(parsed);
}


#ifdef GLYPHCAST_HAVE_MPI
// Of every rank, gathered on rank 0: the median, least and most.
struct Spread {
    double min = 0, median = 0, max = 0;
};
Spread gatherSpread(double v, const dist::Ranks& ranks) {
    std::vector<double> all(static_cast<std::size_t>(ranks.size()));
    MPI_Gather(&v, 1, MPI_DOUBLE, all.data(), 1, MPI_DOUBLE, 0, ranks.comm());
    Spread s;
    if (ranks.rank() != 0) return s;
    s.min = *std::min_element(all.begin(), all.end());
    s.max = *std::max_element(all.begin(), all.end());
    s.median = tools::median(all);
    return s;
}

// glyphcast-render under mpirun (docs/DISTRIBUTED.md): each rank keeps the particles of its
// region of space (a k-d split balanced by count), renders them with the whole set's projection,
// and IceT composites the G-buffers by depth onto rank 0, which shades and writes the image. A
// still (--frames K) or the cameras of a --path over the loaded timestep.
int renderOnRanks(int argc, char** argv) {
    dist::Ranks ranks(argc, argv);
    CommandLine& cl = commandLine();
    cl.parse(argc, argv);
    RenderArgs a = readArgs(cl);
    // On ranks auto is the GL path for now (what the ranks' tests compare); --renderer cpu ray
    // casts each rank's region, and IceT composites its layers as the GL path's.
    const protocol::RendererKind engine = a.renderer == protocol::RendererKind::Cpu ? protocol::RendererKind::Cpu : protocol::RendererKind::Gl;
    const bool root = ranks.rank() == 0;
    // Every rank reads its share of the timestep's rows where the format allows (else the whole
    // timestep, keeping its share of the rows), which then move to the ranks whose regions hold them.
    std::optional<Loaded> loaded = openData(a);
    int ok = loaded ? 1 : 0;
    MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, ranks.comm());
    if (!ok) return 1;
    if (!root) loaded->options.progress = nullptr;
    const auto t0 = Clock::now();
    bool shared = false;
    data::ParticleSet set;
    try {
        set = dist::loadShares(*loaded->source, loaded->frame, loaded->options, ranks.comm(), &shared, !cl.has("whole-timesteps"));
    } catch (const std::exception& e) {  // the same on every rank (loadShares agrees on failures)
        if (root) std::fprintf(stderr, "glyphcast-render: %s\n", e.what());
        return 1;
    }
    const double readMs = msSince(t0);
    if (set.whole->particles == 0) {
        if (root) std::fprintf(stderr, "glyphcast-render: %s frame %zu holds no particles\n", loaded->source->name().c_str(), loaded->frame);
        return 1;
    }
    a.frame = loaded->frame;
    // Each part is drawn with the whole set's bounds and typical radius, as one process would.
    const protocol::Box3 bounds = set.whole->sphereBounds;
    const auto t1 = Clock::now();
    const dist::Partition partition = dist::balancedPartition(dist::reduceCentreBounds(set, ranks.comm()), ranks.size(), dist::binCounter(set, ranks.comm()));
    dist::exchangeParticles(set, partition, ranks.comm());
    const double exchangeMs = msSince(t1);
    const protocol::Camera camera = chooseCamera(a, bounds);
    try {
        // On GPU nodes each rank takes the device of its local rank (--egl-device pins one).
        gl::EglOptions egl{a.device, false};
        egl.hardwareIndex = ranks.localRank();
        gl::EglContext context(egl);
        const glm::ivec3 grid = a.gridSpec.resolve(set.centreBounds());
        const std::size_t kept = set.size();
        gl::Scene scene(std::move(set), grid, a.positions, 0, true, engine == protocol::RendererKind::Cpu ? gl::Residency::Host : gl::Residency::Gpu);
        gl::FrameRenderer renderer(engine, a.cpuThreads);
        dist::RankRenderer ranker(ranks.comm(), cl.has("shared-occluders"));
        completeFrameSettings(a, scene.particles().types);
        encode::ImageWriteOptions writeOptions;
        writeOptions.jpegQuality = a.quality;
        std::vector<protocol::CameraSample> cameras;
        if (!a.pathArg.empty()) {
            const protocol::CameraPath path = readPath(a.pathArg);
            const std::size_t frames = a.pathFrames ? a.pathFrames : protocol::pathFrameCount(path, a.pathFps);
            auto sampled = protocol::samplePath(path, frames, bounds, static_cast<double>(a.width) / a.height);
            if (auto* e = std::get_if<std::string>(&sampled)) usageError("--path " + a.pathArg + ": " + *e);
            cameras = std::get<std::vector<protocol::CameraSample>>(sampled);
            for (const protocol::CameraSample& c : cameras)
                if (c.timestep != a.frame) usageError("--path: on ranks a path stays on the loaded timestep (--frame)");
        } else {
            for (int f = 0; f < a.frames; ++f) cameras.push_back(protocol::CameraSample{0.0, camera, a.frame});
        }
        const Spread particles = gatherSpread(static_cast<double>(kept), ranks);
        if (root)
            std::printf("ranks     %d: %llu particles, %.0f to %.0f a rank (median %.0f); %s in %.1f ms, split and exchanged in %.1f ms\n", ranks.size(),
                        static_cast<unsigned long long>(scene.particles().whole->particles), particles.min, particles.max, particles.median,
                        shared ? "each read its share of the rows" : "each read the whole timestep", readMs, exchangeMs);
        std::vector<double> renderMs, compositeMs, totalMs;
        for (std::size_t k = 0; k < cameras.size(); ++k) {
            const dist::RankRenderer::Frame f = ranker.render(renderer, scene, cameras[k].camera, a.width, a.height, a.frameSettings);
            // Each frame's slowest rank, and rank 0's whole frame.
            const Spread local = gatherSpread(f.local.wallMs, ranks);
            const Spread composite = gatherSpread(f.composite.compositeMs, ranks);
            const Spread drawn = gatherSpread(static_cast<double>(f.local.glyphsDrawn()), ranks);
            double sums[2] = {static_cast<double>(f.local.glyphsDrawn()), static_cast<double>(f.local.candidates)};
            MPI_Allreduce(MPI_IN_PLACE, sums, 2, MPI_DOUBLE, MPI_SUM, ranks.comm());
            if (!root) continue;
            renderMs.push_back(local.max);
            compositeMs.push_back(composite.max);
            totalMs.push_back(f.totalMs);
            const std::string out = a.pathArg.empty() ? a.outPath : *tools::framePattern(a.outPath, k);
            if (!a.pathArg.empty() || k + 1 == cameras.size()) {
                encode::writeImageFile(out, renderer.read(encode::imageFormatForPath(out) == protocol::ImageFormat::Exr), writeOptions);
                std::printf("frame %zu  render %.1f ms (slowest rank; fastest %.1f), read %.1f, composite %.1f (IceT %.1f, %llu B sent), shade %.1f, total %.1f ms; occluders shared in %.1f ms; glyphs %.0f to %.0f a rank, %.0f in all, of %.0f candidates; wrote %s\n",
                            k, local.max, local.min, f.readMs, composite.max, f.composite.icetCompositeMs,
                            static_cast<unsigned long long>(f.composite.bytesSent), f.shadeMs, f.totalMs, f.shareMs, drawn.min, drawn.max, sums[0], sums[1], out.c_str());
            }
        }
        if (root && cameras.size() > 1)
            std::printf("frames    %zu: median render %.1f ms (slowest rank), composite %.1f ms, total %.1f ms\n", cameras.size(), tools::median(renderMs),
                        tools::median(compositeMs), tools::median(totalMs));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "glyphcast-render (rank %d): %s\n", ranks.rank(), e.what());
        MPI_Abort(ranks.comm(), 1);
    }
    return 0;
}
#endif

} // namespace

int main(int argc, char** argv) {
    glyphcast::tools::useHugePagesForMalloc(argv);
#ifdef GLYPHCAST_HAVE_MPI
    if (dist::launchedByMpi()) return renderOnRanks(argc, argv);
#else
    if (const int refused = dist::refuseRanksWithoutMpi("glyphcast-render")) return refused;
#endif
    CommandLine& cl = commandLine();
    cl.parse(argc, argv);
    if (cl.has("list-devices")) {
        std::fputs(gl::EglContext::describeDevices().c_str(), stdout);
        return 0;
    }
    RenderArgs a = readArgs(cl);
    std::optional<Loaded> loaded = load(a);
    if (!loaded) return 1;
    a.frame = loaded->frame;
    const protocol::Box3 bounds = loaded->set.sphereBounds();
    const protocol::Camera camera = chooseCamera(a, bounds);
    try {
        StillTimes t;
        t.loadMs = loaded->ms;
        auto t0 = Clock::now();
        gl::EglContext context(gl::EglOptions{a.device, false});
        t.contextMs = msSince(t0);
        t0 = Clock::now();
        SetFacts facts;
        facts.count = loaded->set.size();
        facts.skipped = loaded->set.skippedNonFinite;
        facts.typeCount = loaded->set.types.size();
        facts.grid = a.gridSpec.resolve(loaded->set.centreBounds());
        const protocol::RendererKind engine = gl::FrameRenderer::resolve(a.renderer);
        const gl::Residency residency = engine == protocol::RendererKind::Cpu ? gl::Residency::Host : gl::Residency::Gpu;
        gl::Scene scene(std::move(loaded->set), facts.grid, a.positions, 0, true, residency);
        facts.hostBytes = scene.particles().bytesPerParticle();
        facts.gridMb = static_cast<double>(scene.hostBytes() - scene.particles().hostBytes()) / 1e6;
        gl::FrameRenderer renderer(engine, a.cpuThreads);
        glFinish();
        t.uploadMs = msSince(t0);
        completeFrameSettings(a, scene.particles().types);
        encode::ImageWriteOptions writeOptions;
        writeOptions.jpegQuality = a.quality;
        if (!a.pathArg.empty()) {
            tools::PathRender job{a.pathArg, a.pathFrames, a.pathFps, a.width, a.height, a.frameSettings, a.outPath, writeOptions, a.statsJson, a.gridSpec, a.positions};
            return tools::renderPath(job, readPath(a.pathArg), *loaded->source, loaded->options, a.frame, scene, renderer, bounds);
        }
        renderStill(a, *loaded->source, facts, scene, renderer, context, camera, writeOptions, t);
    } catch (const gl::GlError& e) {
        std::fprintf(stderr, "glyphcast-render: %s\n", e.what());
        return 1;
    } catch (const encode::ImageWriteError& e) {
        std::fprintf(stderr, "glyphcast-render: %s\n", e.what());
        return 1;
    }
    return 0;
}
