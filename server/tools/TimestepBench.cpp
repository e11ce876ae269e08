// glyphcast-bench timesteps: what carrying the culling across timesteps buys while a trajectory
// plays. The synthetic trajectory of `glyphcast-bench trajectory` (the crack, atoms vibrating,
// its halves drawn apart), keyed as a LAMMPS dump's ids key it, is held in memory as scenes;
// each frame shows the next timestep (a trajectory playing at one frame a timestep), with the
// camera still or orbiting. The same frames are rendered with the owners carried by key and
// started cold (first-frame seeding), interleaved in one run, so the two are comparable. The
// timesteps are held twice: each sorted into its grid afresh, and each gathered into the last
// one's order and gridded on its layout (data::FrameLayout, what the server's loaders do), so
// what keeping a layout saves in preparing and costs in drawing is measured in the same run.

#include "server/tools/Bench.h"
#include "server/tools/CommandLine.h"
#include "server/tools/Median.h"

#include "protocol/CameraJson.h"
#include "renderer/data/PreparedFrame.h"
#include "renderer/data/Synthetic.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/Scene.h"

#include <glm/trigonometric.hpp>

#include <chrono>
#include <cstdio>
#include <memory>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

namespace glyphcast::tools {
namespace {

constexpr const char* kSynopsis = R"(usage: glyphcast-bench timesteps [options]

A trajectory playing, one frame a timestep, with the culling carried across timesteps (last
timestep's pixel owners, found by key, as the first occluders) and started cold each timestep
(first-frame seeding), the two interleaved in one run. Reports, for a still camera and one
orbiting 1 degree a frame, the median frame time and glyphs drawn of the timestep frames
(the first timestep not counted), and how many owners were carried; then the same carried
frames on timesteps that kept the last one's grid layout (gathered by key, boxes recomputed,
as the server's loaders make them) against timesteps sorted afresh, and what each took to
prepare.)";

struct Result {
    std::vector<double> ms, glyphs, carried;
};

} // namespace

int timesteps(const std::vector<std::string>& args) {
    CommandLine cl("glyphcast-bench timesteps", kSynopsis);
    cl.add()("particles", CommandLine::value("N"), "atoms (default 1000000)")
        ("timesteps", CommandLine::value("T"), "timesteps (default 8)")
        ("size", CommandLine::value("PX"), "frame width and height (default 512)")
        ("runs", CommandLine::value("R"), "passes over the trajectory for each way (default 3)")
        ("egl-device", CommandLine::value("N"), "EGL device index");
    cl.parse(args);
    const auto n = static_cast<std::uint64_t>(cl.integer("particles", 1000, 1l << 32, 1000000));
    const int steps = static_cast<int>(cl.integer("timesteps", 2, 1000, 8));
    const int size = static_cast<int>(cl.integer("size", 16, 8192, 512));
    const int runs = static_cast<int>(cl.integer("runs", 1, 100, 3));
    const int device = static_cast<int>(cl.integer("egl-device", 0, 64, -1));

    gl::EglContext context(gl::EglOptions{device, false});
    const data::ParticleSet base = data::generateSynthetic({"crack", n, 1, 2.0});
    const protocol::Box3 box = base.centreBounds().inflated(1.0);
    const glm::ivec3 grid = data::GridSpec{}.resolve(base.centreBounds());
    std::vector<std::unique_ptr<gl::Scene>> scenes, keptScenes;
    std::vector<double> sortMs, keepMs;
    double sortedLooseness = 0, keptLooseness = 0;
    std::optional<data::FrameLayout> layout;
    using Clock = std::chrono::steady_clock;
    for (int t = 0; t < steps; ++t) {
        data::ParticleSet s = base;
        s.keys.resize(s.size());
        std::iota(s.keys.begin(), s.keys.end(), 1u);  // LAMMPS ids
        for (std::size_t i = 0; i < s.size(); ++i) s.positions[i] = trajectoryPosition(base, box, i, t);
        data::ParticleSet copy = s;
        const auto t0 = Clock::now();
        data::PreparedFrame sorted = data::prepareFrame(std::move(s), grid, data::PositionStorage::Float);
        const auto t1 = Clock::now();
        data::PreparedFrame kept = data::prepareFrame(std::move(copy), grid, data::PositionStorage::Float, 0, layout ? &*layout : nullptr);
        const auto t2 = Clock::now();
        if (t > 0) {
            if (kept.grid.reuses() == 0) std::printf("timestep %d: sorted afresh (the layout loosened too far)\n", t);
            sortMs.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
            keepMs.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
        }
        if (t == steps - 1) {
            sortedLooseness = sorted.grid.looseness();
            keptLooseness = kept.grid.looseness();
        }
        layout = data::FrameLayout{kept.keys, kept.grid.layout()};
        scenes.push_back(std::make_unique<gl::Scene>(std::move(sorted)));
        keptScenes.push_back(std::make_unique<gl::Scene>(std::move(kept)));
    }
    std::printf("glyphcast-bench timesteps: %s (%s), %llu atoms x %d timesteps, %dx%d, %d runs\n", context.renderer().c_str(), context.platform().c_str(),
                static_cast<unsigned long long>(n), steps, size, size, runs);
    std::printf("prepared (sorted into the grid, on every core): sorted afresh %.1f ms, on the last timestep's layout %.1f ms (medians of %d timesteps); "
                "block looseness at the last timestep %.1f sorted, %.1f kept\n",
                median(sortMs), median(keepMs), steps - 1, sortedLooseness, keptLooseness);
    const protocol::Camera start = protocol::namedView(protocol::ViewName::Iso, scenes[0]->bounds(), 1.0);

    for (const double degrees : {0.0, 1.0}) {
        Result carried, cold, keptCarried;
        for (int r = 0; r < runs; ++r)
            for (const int way : {0, 1, 2}) {  // carried, cold, carried on kept layouts
                gl::FrameSettings s;
                s.carryOwners = way != 1;
                gl::FrameRenderer renderer;
                Result& out = way == 0 ? carried : way == 1 ? cold : keptCarried;
                const std::vector<std::unique_ptr<gl::Scene>>& shown = way == 2 ? keptScenes : scenes;
                for (int t = 0; t < steps; ++t) {
                    const protocol::Camera c = protocol::orbit(start, glm::radians(degrees * t), 0.0);
                    if (t == 0) renderer.render(*shown[0], c, size, size, s);  // the viewer was looking already
                    const gl::FrameStats f = renderer.render(*shown[static_cast<std::size_t>(t)], c, size, size, s);
                    if (t == 0) continue;
                    out.ms.push_back(f.wallMs);
                    out.glyphs.push_back(static_cast<double>(f.glyphsDrawn()));
                    out.carried.push_back(static_cast<double>(f.carriedOwners));
                }
            }
        const double a = median(carried.ms), b = median(cold.ms);
        std::printf("%s: carried %.1f ms (%.0f glyphs, %.0f owners carried), cold %.1f ms (%.0f glyphs); carried/cold %.2f\n",
                    degrees == 0 ? "still camera" : "orbit 1 deg/frame", a, median(carried.glyphs), median(carried.carried), b, median(cold.glyphs),
                    b > 0 ? a / b : 0.0);
        const double k = median(keptCarried.ms);
        std::printf("%s, kept layouts: carried %.1f ms (%.0f glyphs, %.0f owners carried); kept/sorted %.2f\n", degrees == 0 ? "still camera" : "orbit 1 deg/frame", k,
                    median(keptCarried.glyphs), median(keptCarried.carried), a > 0 ? k / a : 0.0);
    }
    return 0;
}

} // namespace glyphcast::tools
