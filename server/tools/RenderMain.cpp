// glyphcast-render: one still of a data set, offline. See --help.

#include "server/tools/FrameStatsReport.h"
#include "server/tools/HugePages.h"
#include "server/tools/Median.h"
#include "protocol/CameraJson.h"
#include "protocol/CameraPath.h"
#include "renderer/ShadingModel.h"
#include "renderer/ViewParams.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/GlError.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/Scene.h"
#include "server/encode/ImageFile.h"

#include <chrono>
#include <cstdio>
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
using Clock = std::chrono::steady_clock;

constexpr const char* kUsage = R"(usage: glyphcast-render --data SPEC --out FILE [options]

Renders one still of a particle data set as ray-cast spheres, headless (EGL).

  --data SPEC          a file (MMPLD, LAMMPS dump, XYZ/extended XYZ, GRO, PDB; recognised by
                       content) or synthetic:crack | synthetic:ablation | synthetic:random,
                       with parameters after '?': n=, seed=, aspect= (synthetic);
                       frame=, radius=, colour=, format= (files)
  --out FILE           .png, .jpg or .exr (EXR adds a Z channel of view distances)
  --size WxH           image size in pixels (default 1024x1024)
  --view NAME          front | back | top | side | iso (default front)
  --camera JSON|@FILE  {"eye":[x,y,z],"target":[x,y,z],"up":[x,y,z],"fov":deg} instead of --view
  --fov DEG            vertical field of view for --view (default 30)
  --frame N            timestep / frame index (default 0)
  --colour-by NAME     colour by a scalar column with viridis (see the loader's columns)
  --radius R           one radius for every particle type
  --splat-threshold PX glyphs smaller than this many pixels are drawn as one-pixel splats (1)
  --background R,G,B   background colour in 0..1 (default 0.08,0.09,0.11)
  --quality Q          JPEG quality 1..100 (default 92)
  --culling MODE       none | cell | vertex | both (default both); the image is the same
  --cell-test METHOD   hzb | queries: cell boxes against the HZB in one compute dispatch, or
                       one hardware occlusion query each (default hzb)
  --hole-fill MODE     runners-up | owner-blocks | off: what fills the gaps last frame's owners
                       leave after a camera move before anything is tested (default
                       runners-up; docs/RENDERING.md, "A moving camera"); the image is the same
  --one-round          no second culling round when the first lets many glyphs through
  --no-pixel-test      what the culling pass lets through is drawn without being tested again
                       pixel by pixel (docs/RENDERING.md); the image is the same
  --grid N|NxMxK|auto  culling grid resolution (default 15); auto: about 15^3 cells, shaped
                       to the data so cells are near cubes
  --positions float|16bit
                       how positions are held (default float): 16bit stores 16-bit offsets on
                       a lattice per block of 128 particles (6 B instead of 12, the largest
                       move is printed; docs/ACCURACY.md)
  --path FILE.json     render a camera path (docs/PROTOCOL.md, "Camera paths") instead of one
                       still: --out then needs a frame number pattern, e.g. frames/%05d.png
  --fps N              frames per second of path time (default 24), or
  --path-frames K      exactly K frames along the path
  --stats-json FILE    with --path: every frame's statistics (cells visible, owners, glyphs
                       drawn, culled by cell and HZB, frame ms, GPU stages) as a JSON array
  --frames K           render K frames and report the last, and the median time of frames 2-K
                       (the first frame has no owners from a previous one and pre-passes the
                       nearest cells instead)
  --splats auto|raster|compute|points
                       how splats reach the G-buffer (default auto: computed on a CPU
                       rasteriser when a pass draws many, else quads; points: GL_POINTS, for
                       comparison); the image is the same
  --sync-stages        finish each stage before the next, so the per-stage GPU times are
                       honest on llvmpipe (whose rasteriser runs behind); slower
  --egl-device N       EGL device index (default: the first hardware device, else software)
  --list-devices       print the EGL devices and exit
)";

[[noreturn]] void usageError(const std::string& message) {
    std::fprintf(stderr, "glyphcast-render: %s\n(see --help)\n", message.c_str());
    std::exit(2);
}

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

bool parseSize(const std::string& s, int& w, int& h) {
    const std::size_t x = s.find('x');
    if (x == std::string::npos) return false;
    try {
        std::size_t used = 0;
        w = std::stoi(s.substr(0, x), &used);
        if (used != x) return false;
        h = std::stoi(s.substr(x + 1), &used);
        if (used != s.size() - x - 1) return false;
    } catch (const std::exception&) {
        return false;
    }
    return w > 0 && h > 0 && w <= 16384 && h <= 16384;
}

double parseNumberArg(const std::string& flag, const std::string& value) {
    try {
        std::size_t used = 0;
        const double v = std::stod(value, &used);
        if (used == value.size() && std::isfinite(v)) return v;
    } catch (const std::exception&) {
    }
    usageError(flag + " needs a number, got \"" + value + "\"");
}

// `pattern` with its one %d / %0Nd replaced by k; nullopt when it has none, more, or another %.
std::optional<std::string> framePattern(const std::string& pattern, std::size_t k) {
    std::string out;
    int conversions = 0;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
        if (pattern[i] != '%') {
            out.push_back(pattern[i]);
            continue;
        }
        if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
            out.push_back('%');
            ++i;
            continue;
        }
        std::size_t j = i + 1;
        const bool zero = j < pattern.size() && pattern[j] == '0';
        if (zero) ++j;
        int width = 0;
        while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j])) && width < 100) width = width * 10 + (pattern[j++] - '0');
        if (j >= pattern.size() || pattern[j] != 'd' || width > 20) return std::nullopt;
        std::string number = std::to_string(k);
        if (static_cast<int>(number.size()) < width) number.insert(0, static_cast<std::size_t>(width) - number.size(), zero ? '0' : ' ');
        out += number;
        ++conversions;
        i = j;
    }
    if (conversions != 1) return std::nullopt;
    return out;
}

std::string readTextFile(const std::string& path) {
    std::ifstream in(path);
    if (!in) usageError("cannot read " + path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

using tools::median;

// --path: every camera of the path into its own file; the renderer keeps its occluders from
// frame to frame, as the server's jobs do. Timesteps the path keys are loaded as it reaches them.
int renderPath(const std::string& pathFile, std::size_t frameCount, double fps, ParticleSource& source, const LoadOptions& options,
               std::size_t loadedFrame, Scene& scene, FrameRenderer& renderer, const GridSpec& gridSpec, PositionStorage positions, const Box3& bounds, int width,
               int height, const FrameSettings& settings, const std::string& outPattern, const ImageWriteOptions& writeOptions,
               const std::string& statsJson) {
    auto parsed = parseCameraPath(readTextFile(pathFile));
    if (auto* e = std::get_if<std::string>(&parsed)) usageError("--path " + pathFile + ": " + *e);
    const CameraPath& path = std::get<CameraPath>(parsed);
    const std::size_t n = frameCount ? frameCount : pathFrameCount(path, fps);
    auto sampled = samplePath(path, n, bounds, static_cast<double>(width) / height);
    if (auto* e = std::get_if<std::string>(&sampled)) {
        std::fprintf(stderr, "glyphcast-render: --path %s: %s\n", pathFile.c_str(), e->c_str());
        return 1;
    }
    const auto& samples = std::get<std::vector<CameraSample>>(sampled);
    for (const CameraSample& c : samples)
        if (c.timestep >= source.frameCount()) {
            std::fprintf(stderr, "glyphcast-render: --path %s asks for timestep %llu; %s has %zu\n", pathFile.c_str(),
                         static_cast<unsigned long long>(c.timestep), source.name().c_str(), source.frameCount());
            return 1;
        }
    const bool exr = imageFormatForPath(outPattern) == ImageFormat::Exr;
    // Movie frames: zlib level 1, as the server's stills and jobs (about twice as fast as 6 for
    // ~10% more bytes, platform.md).
    ImageWriteOptions frameOptions = writeOptions;
    frameOptions.pngCompression = 1;
    std::unique_ptr<Scene> other;  // a timestep other than the loaded one
    std::uint64_t otherStep = 0;
    std::vector<double> renderMs, writeMs;
    std::vector<FrameStats> frameStats;
    double loadMs = 0;
    const auto start = Clock::now();
    for (std::size_t k = 0; k < samples.size(); ++k) {
        const CameraSample& c = samples[k];
        Scene* current = &scene;
        if (c.timestep != loadedFrame) {
            if (!other || otherStep != c.timestep) {
                const auto t0 = Clock::now();
                LoadOptions quiet = options;
                quiet.progress = nullptr;
                auto loaded = loadFrame(source, static_cast<std::size_t>(c.timestep), quiet);
                if (auto* err = std::get_if<DataError>(&loaded)) {
                    std::fprintf(stderr, "glyphcast-render: %s\n", err->what());
                    return 1;
                }
                ParticleSet set = std::move(std::get<ParticleSet>(loaded));
                const glm::ivec3 grid = gridSpec.resolve(set.centreBounds());
                other.reset();
                other = std::make_unique<Scene>(std::move(set), grid, positions);
                otherStep = c.timestep;
                loadMs += msSince(t0);
            }
            current = other.get();
        }
        auto t0 = Clock::now();
        frameStats.push_back(renderer.render(*current, c.camera, width, height, settings));
        const Image image = renderer.read(exr);
        renderMs.push_back(msSince(t0));
        std::printf("frame %-4zu %s\n", k, tools::frameStatsLine(frameStats.back()).c_str());
        t0 = Clock::now();
        const std::string file = *framePattern(outPattern, k);
        const std::filesystem::path parent = std::filesystem::path(file).parent_path();
        if (!parent.empty()) std::filesystem::create_directories(parent);
        writeImageFile(file, image, frameOptions);
        writeMs.push_back(msSince(t0));
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    std::printf("path      %s: %zu frames over %.3g s of path time, %dx%d\n", pathFile.c_str(), samples.size(), path.duration() - path.startTime(),
                width, height);
    std::printf("time      %.2f s, %.2f frames/s; per frame (median) render and readback %.1f ms, write %.1f ms; loading timesteps %.0f ms\n",
                seconds, static_cast<double>(samples.size()) / seconds, median(renderMs), median(writeMs), loadMs);
    std::vector<double> frameMs, drawn;
    for (std::size_t k = std::min<std::size_t>(1, frameStats.size() - 1); k < frameStats.size(); ++k) {
        frameMs.push_back(frameStats[k].wallMs);
        drawn.push_back(static_cast<double>(frameStats[k].glyphsDrawn()));
    }
    std::printf("frames    median of frames %zu-%zu: frame %.1f ms, %.0f glyphs drawn\n", std::min<std::size_t>(2, samples.size()), samples.size(),
                median(frameMs), median(drawn));
    std::printf("wrote     %s ... %s\n", framePattern(outPattern, 0)->c_str(), framePattern(outPattern, samples.size() - 1)->c_str());
    if (!statsJson.empty()) {
        std::ofstream out(statsJson);
        out << "[\n";
        for (std::size_t k = 0; k < frameStats.size(); ++k) {
            out << "  ";
            tools::writeFrameStatsJson(out, frameStats[k]);
            out << (k + 1 < frameStats.size() ? ",\n" : "\n");
        }
        out << "]\n";
        if (!out) {
            std::fprintf(stderr, "glyphcast-render: cannot write %s\n", statsJson.c_str());
            return 1;
        }
        std::printf("wrote     %s\n", statsJson.c_str());
    }
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    glyphcast::tools::useHugePagesForMalloc(argv);
    std::string dataSpec, outPath, cameraArg, viewArg = "front", colourBy;
    int width = 1024, height = 1024, quality = 92, device = -1;
    std::size_t frame = 0;
    double fov = 30.0, splat = shading::kDefaultSplatThresholdPx;
    std::optional<float> radius;
    glm::vec4 background(0.08f, 0.09f, 0.11f, 1.0f);
    FrameSettings frameSettings;
    GridSpec gridSpec;
    PositionStorage positions = PositionStorage::Float;
    int frames = 1;
    std::string pathArg, statsJson;
    double pathFps = 24.0;
    std::size_t pathFrames = 0;

    std::vector<std::string> args(argv + 1, argv + argc);
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        auto value = [&]() -> const std::string& {
            if (i + 1 >= args.size()) usageError(a + " needs a value");
            return args[++i];
        };
        if (a == "--help" || a == "-h") {
            std::fputs(kUsage, stdout);
            return 0;
        } else if (a == "--list-devices") {
            std::fputs(EglContext::describeDevices().c_str(), stdout);
            return 0;
        } else if (a == "--data") dataSpec = value();
        else if (a == "--out") outPath = value();
        else if (a == "--size") {
            if (!parseSize(value(), width, height)) usageError("--size needs WxH with 1..16384 pixels each, got \"" + args[i] + "\"");
        } else if (a == "--view") viewArg = value();
        else if (a == "--camera") cameraArg = value();
        else if (a == "--fov") fov = parseNumberArg(a, value());
        else if (a == "--frame") frame = static_cast<std::size_t>(std::max(0.0, parseNumberArg(a, value())));
        else if (a == "--colour-by" || a == "--color-by") colourBy = value();
        else if (a == "--radius") radius = static_cast<float>(parseNumberArg(a, value()));
        else if (a == "--splat-threshold") splat = parseNumberArg(a, value());
        else if (a == "--quality") quality = static_cast<int>(parseNumberArg(a, value()));
        else if (a == "--egl-device") device = static_cast<int>(parseNumberArg(a, value()));
        else if (a == "--culling") {
            const auto m = parseCullingMode(value());
            if (!m) usageError("--culling must be none, cell, vertex or both");
            frameSettings.culling = *m;
        } else if (a == "--cell-test") {
            const auto m = parseCellTestMethod(value());
            if (!m) usageError("--cell-test must be hzb or queries");
            frameSettings.cellTest = *m;
        } else if (a == "--hole-fill") {
            const auto m = parseHoleFillMode(value());
            if (!m) usageError("--hole-fill must be runners-up, owner-blocks or off");
            frameSettings.holeFill = *m;
        } else if (a == "--one-round") frameSettings.secondRound = false;
        else if (a == "--no-pixel-test") frameSettings.exactTest = false;
        else if (a == "--grid") {
            const auto g = parseGridSpec(value());
            if (!g) usageError("--grid needs N, NxMxK with 1..1024 cells per axis, or auto");
            gridSpec = *g;
        } else if (a == "--positions") {
            const auto p = parsePositionStorage(value());
            if (!p) usageError("--positions must be float or 16bit");
            positions = *p;
        } else if (a == "--frames") {
            frames = static_cast<int>(parseNumberArg(a, value()));
            if (frames < 1 || frames > 1000) usageError("--frames must be 1..1000");
        } else if (a == "--splats") {
            const std::string v = value();
            if (v == "auto") frameSettings.splats = SplatMode::Auto;
            else if (v == "raster") frameSettings.splats = SplatMode::Raster;
            else if (v == "compute") frameSettings.splats = SplatMode::Compute;
            else if (v == "points") frameSettings.splats = SplatMode::Points;
            else usageError("--splats must be auto, raster, compute or points");
        } else if (a == "--sync-stages") frameSettings.syncStages = true;
        else if (a == "--path") pathArg = value();
        else if (a == "--stats-json") statsJson = value();
        else if (a == "--fps") {
            pathFps = parseNumberArg(a, value());
            if (!(pathFps > 0 && pathFps <= 1000)) usageError("--fps must be in (0, 1000]");
        } else if (a == "--path-frames") {
            const double k = parseNumberArg(a, value());
            if (!(k >= 1 && k <= static_cast<double>(kMaxPathFrames))) usageError("--path-frames must be 1.." + std::to_string(kMaxPathFrames));
            pathFrames = static_cast<std::size_t>(k);
        }
        else if (a == "--background") {
            const std::string& v = value();
            if (std::sscanf(v.c_str(), "%f,%f,%f", &background.r, &background.g, &background.b) != 3) usageError("--background needs R,G,B");
        } else usageError("unknown option " + a);
    }
    if (dataSpec.empty()) usageError("--data is required");
    if (outPath.empty()) usageError("--out is required");
    if (!imageFormatForPath(outPath)) usageError("--out must end in .png, .jpg or .exr");
    if (!pathArg.empty() && !framePattern(outPath, 0)) usageError("with --path, --out needs one frame number pattern such as %05d (frames/%05d.png)");
    if (!pathArg.empty() && !cameraArg.empty()) usageError("give --path or --camera, not both");
    if (!statsJson.empty() && pathArg.empty()) usageError("--stats-json needs --path");
    if (radius && !(*radius > 0)) usageError("--radius must be positive");

    // Load.
    auto t0 = Clock::now();
    auto opened = openSource(dataSpec);
    if (auto* err = std::get_if<DataError>(&opened)) {
        std::fprintf(stderr, "glyphcast-render: %s\n", err->what());
        return 1;
    }
    auto& source = *std::get<std::unique_ptr<ParticleSource>>(opened);
    LoadOptions options;
    options.colourBy = colourBy;
    options.radius = radius;
    applySpecParams(parseDataSpec(dataSpec), options, frame);
    options.progress = [](std::uint64_t done, std::uint64_t total) {
        std::fprintf(stderr, "\rloading %3.0f%%", 100.0 * static_cast<double>(done) / static_cast<double>(total));
        if (done == total) std::fputc('\n', stderr);
    };
    auto loaded = loadFrame(source, frame, options);
    if (auto* err = std::get_if<DataError>(&loaded)) {
        std::fprintf(stderr, "glyphcast-render: %s\n", err->what());
        return 1;
    }
    ParticleSet loadedSet = std::move(std::get<ParticleSet>(loaded));
    const double loadMs = msSince(t0);
    if (loadedSet.size() == 0) {
        std::fprintf(stderr, "glyphcast-render: %s frame %zu holds no particles\n", source.name().c_str(), frame);
        return 1;
    }
    const ParticleSet& set = loadedSet;

    // Camera.
    const Box3 bounds = set.sphereBounds();
    Camera camera;
    if (!cameraArg.empty()) {
        const std::string text = cameraArg[0] == '@' ? readTextFile(cameraArg.substr(1)) : cameraArg;
        auto parsed = parseCameraJson(text);
        if (auto* err = std::get_if<CameraParseError>(&parsed)) usageError("--camera: " + err->message);
        camera = std::get<Camera>(parsed);
    } else {
        const auto view = parseViewName(viewArg);
        if (!view) usageError("--view must be front, back, top, side or iso");
        if (!(fov > 0 && fov < 180)) usageError("--fov must be inside (0, 180)");
        camera = namedView(*view, bounds, static_cast<double>(width) / height, fov);
    }

    try {
        t0 = Clock::now();
        EglContext context(EglOptions{device, false});
        const double contextMs = msSince(t0);
        t0 = Clock::now();
        const std::size_t count = set.size();
        const std::uint64_t skipped = set.skippedNonFinite;
        const std::size_t typeCount = set.types.size();
        const glm::ivec3 gridResolution = gridSpec.resolve(loadedSet.centreBounds());
        Scene scene(std::move(loadedSet), gridResolution, positions);
        const double hostBytes = scene.particles().bytesPerParticle();
        const double gridMb = static_cast<double>(scene.hostBytes() - scene.particles().hostBytes()) / 1e6;
        FrameRenderer renderer;
        glFinish();
        const double uploadMs = msSince(t0);
        frameSettings.splatThresholdPx = static_cast<float>(splat);
        frameSettings.background = glm::vec3(background);
        ImageWriteOptions writeOptions;
        writeOptions.jpegQuality = quality;
        if (!pathArg.empty()) return renderPath(pathArg, pathFrames, pathFps, source, options, frame, scene, renderer, gridSpec, positions, bounds, width, height,
                                                frameSettings, outPath, writeOptions, statsJson);
        FrameStats stats;
        std::vector<double> laterFrames;  // wall times of frames 2..K: with last frame's owners
        for (int f = 0; f < frames; ++f) {
            stats = renderer.render(scene, camera, width, height, frameSettings);
            if (f > 0) laterFrames.push_back(stats.wallMs);
        }
        t0 = Clock::now();
        const Image image = renderer.read(imageFormatForPath(outPath) == ImageFormat::Exr);
        const double readMs = msSince(t0);
        t0 = Clock::now();
        writeImageFile(outPath, image, writeOptions);
        const double writeMs = msSince(t0);

        std::printf("data      %s (%s, frame %zu of %zu)\n", source.name().c_str(), source.format().c_str(), frame, source.frameCount());
        std::printf("particles %zu in %zu type%s; %.2f B/particle on the host (and the grid, %.2f MB), %.2f on the GPU", count, typeCount,
                    typeCount == 1 ? "" : "s", hostBytes, gridMb, static_cast<double>(scene.gpuBytes()) / static_cast<double>(count));
        std::printf(" (with the block boxes); frame buffers and glyph lists %.1f MB", static_cast<double>(renderer.gpuBytes()) / 1e6);
        if (scene.positionStorage() == PositionStorage::Quantized16)
            std::printf("; 16-bit positions, largest move %.2g radii", scene.quantization().largestErrorInRadii);
        if (skipped) std::printf("; skipped %llu with NaN/Inf", static_cast<unsigned long long>(skipped));
        std::printf("\ncamera    %s\n", cameraToJson(camera).c_str());
        std::printf("gl        %s (%s), %s\n", context.renderer().c_str(), context.platform().c_str(), context.version().c_str());
        std::printf("culling   %s, cell test %s, grid %dx%dx%d: %zu of %zu non-empty cells visible (%.1f%%), frame %d of %d\n",
                    std::string(cullingModeName(frameSettings.culling)).c_str(), std::string(cellTestMethodName(frameSettings.cellTest)).c_str(),
                    gridResolution.x, gridResolution.y, gridResolution.z, stats.cellsVisible, stats.cellsNonEmpty, stats.cellsVisiblePercent(), frames, frames);
        std::printf("drew      %llu glyphs at %dx%d: %llu last frame's owners first, then %llu ray cast and %llu splatted; culled %llu by cell, %llu by HZB (%llu in whole blocks), %llu outside the view\n",
                    static_cast<unsigned long long>(stats.glyphsDrawn()), width, height, static_cast<unsigned long long>(stats.ownersDrawn),
                    static_cast<unsigned long long>(stats.rayCast), static_cast<unsigned long long>(stats.splatted),
                    static_cast<unsigned long long>(stats.culledByCell), static_cast<unsigned long long>(stats.culledByHzb), static_cast<unsigned long long>(stats.culledByBlock),
                    static_cast<unsigned long long>(stats.culledByView));
        if (stats.fillParticles)
            std::printf("filled    %llu pixels with %llu of %llu glyphs (hole fill %s)%s\n", static_cast<unsigned long long>(stats.filledPixels),
                        static_cast<unsigned long long>(stats.fillers), static_cast<unsigned long long>(stats.fillParticles),
                        std::string(holeFillModeName(frameSettings.holeFill)).c_str(),
                        stats.secondRound ? (", second round over " + std::to_string(stats.secondRound) + " glyphs").c_str() : "");
        std::printf("gpu       ");
        for (int i = 0; i < static_cast<int>(Stage::Count); ++i)
            std::printf("%s%s %.1f", i ? ", " : "", std::string(stageName(static_cast<Stage>(i))).c_str(), stats.gpuMs[static_cast<std::size_t>(i)]);
        std::printf(" ms; total %.1f ms\n", stats.gpuTotalMs);
        std::printf("time      load %.1f ms, context %.1f ms, grid and upload %.1f ms, frame %.1f ms, readback %.1f ms, write %.1f ms\n", loadMs,
                    contextMs, uploadMs, stats.wallMs, readMs, writeMs);
        if (laterFrames.size() > 1)
            std::printf("frames    median of frames 2-%d: %.1f ms\n", frames, tools::median(laterFrames));
        std::printf("wrote     %s\n", outPath.c_str());
    } catch (const GlError& e) {
        std::fprintf(stderr, "glyphcast-render: %s\n", e.what());
        return 1;
    } catch (const ImageWriteError& e) {
        std::fprintf(stderr, "glyphcast-render: %s\n", e.what());
        return 1;
    }
    return 0;
}
