// glyphcast-render: one still of a data set, offline. See --help.

#include "protocol/CameraJson.h"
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
  --grid N|NxMxK|auto  culling grid resolution (default 15); auto: about 15^3 cells, shaped
                       to the data so cells are near cubes
  --frames K           render K frames and report the last (the first frame has no owners
                       from a previous one and pre-passes the nearest cells instead)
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

std::string readTextFile(const std::string& path) {
    std::ifstream in(path);
    if (!in) usageError("cannot read " + path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

} // namespace

int main(int argc, char** argv) {
    std::string dataSpec, outPath, cameraArg, viewArg = "front", colourBy;
    int width = 1024, height = 1024, quality = 92, device = -1;
    std::size_t frame = 0;
    double fov = 30.0, splat = shading::kDefaultSplatThresholdPx;
    std::optional<float> radius;
    glm::vec4 background(0.08f, 0.09f, 0.11f, 1.0f);
    FrameSettings frameSettings;
    GridSpec gridSpec;
    int frames = 1;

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
        } else if (a == "--grid") {
            const auto g = parseGridSpec(value());
            if (!g) usageError("--grid needs N, NxMxK with 1..1024 cells per axis, or auto");
            gridSpec = *g;
        } else if (a == "--frames") {
            frames = static_cast<int>(parseNumberArg(a, value()));
            if (frames < 1 || frames > 1000) usageError("--frames must be 1..1000");
        } else if (a == "--sync-stages") frameSettings.syncStages = true;
        else if (a == "--background") {
            const std::string& v = value();
            if (std::sscanf(v.c_str(), "%f,%f,%f", &background.r, &background.g, &background.b) != 3) usageError("--background needs R,G,B");
        } else usageError("unknown option " + a);
    }
    if (dataSpec.empty()) usageError("--data is required");
    if (outPath.empty()) usageError("--out is required");
    if (!imageFormatForPath(outPath)) usageError("--out must end in .png, .jpg or .exr");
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
        const double hostBytes = set.bytesPerParticle();
        const std::uint64_t skipped = set.skippedNonFinite;
        const std::size_t typeCount = set.types.size();
        const glm::ivec3 gridResolution = gridSpec.resolve(loadedSet.centreBounds());
        Scene scene(std::move(loadedSet), gridResolution);
        FrameRenderer renderer;
        glFinish();
        const double uploadMs = msSince(t0);
        frameSettings.splatThresholdPx = static_cast<float>(splat);
        frameSettings.background = glm::vec3(background);
        FrameStats stats;
        for (int f = 0; f < frames; ++f) stats = renderer.render(scene, camera, width, height, frameSettings);
        t0 = Clock::now();
        const Image image = renderer.read(imageFormatForPath(outPath) == ImageFormat::Exr);
        const double readMs = msSince(t0);
        t0 = Clock::now();
        ImageWriteOptions writeOptions;
        writeOptions.jpegQuality = quality;
        writeImageFile(outPath, image, writeOptions);
        const double writeMs = msSince(t0);

        std::printf("data      %s (%s, frame %zu of %zu)\n", source.name().c_str(), source.format().c_str(), frame, source.frameCount());
        std::printf("particles %zu in %zu type%s; %.2f B/particle on the host, %.2f on the GPU", count, typeCount, typeCount == 1 ? "" : "s",
                    hostBytes, static_cast<double>(scene.gpuBytes()) / static_cast<double>(count));
        std::printf(" (with block boxes); frame buffers and glyph lists %.1f MB", static_cast<double>(renderer.gpuBytes()) / 1e6);
        if (skipped) std::printf("; skipped %llu with NaN/Inf", static_cast<unsigned long long>(skipped));
        std::printf("\ncamera    %s\n", cameraToJson(camera).c_str());
        std::printf("gl        %s (%s), %s\n", context.renderer().c_str(), context.platform().c_str(), context.version().c_str());
        std::printf("culling   %s, cell test %s, grid %dx%dx%d: %zu of %zu non-empty cells visible (%.1f%%), frame %d of %d\n",
                    std::string(cullingModeName(frameSettings.culling)).c_str(), std::string(cellTestMethodName(frameSettings.cellTest)).c_str(),
                    gridResolution.x, gridResolution.y, gridResolution.z, stats.cellsVisible, stats.cellsNonEmpty, stats.cellsVisiblePercent(), frames, frames);
        std::printf("drew      %llu glyphs at %dx%d: %llu last frame's owners first, then %llu ray cast and %llu splatted; culled %llu by cell, %llu by HZB, %llu outside the view\n",
                    static_cast<unsigned long long>(stats.glyphsDrawn()), width, height, static_cast<unsigned long long>(stats.ownersDrawn),
                    static_cast<unsigned long long>(stats.rayCast), static_cast<unsigned long long>(stats.splatted),
                    static_cast<unsigned long long>(stats.culledByCell), static_cast<unsigned long long>(stats.culledByHzb),
                    static_cast<unsigned long long>(stats.culledByView));
        std::printf("gpu       ");
        for (int i = 0; i < static_cast<int>(Stage::Count); ++i)
            std::printf("%s%s %.1f", i ? ", " : "", std::string(stageName(static_cast<Stage>(i))).c_str(), stats.gpuMs[static_cast<std::size_t>(i)]);
        std::printf(" ms; total %.1f ms\n", stats.gpuTotalMs);
        std::printf("time      load %.1f ms, context %.1f ms, grid and upload %.1f ms, frame %.1f ms, readback %.1f ms, write %.1f ms\n", loadMs,
                    contextMs, uploadMs, stats.wallMs, readMs, writeMs);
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
