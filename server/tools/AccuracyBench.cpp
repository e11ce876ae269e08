// glyphcast-bench accuracy: every speed knob's frame time against its image error. See --help.

#include "server/tools/Accuracy.h"
#include "server/tools/Bench.h"
#include "server/tools/CommandLine.h"
#include "server/tools/Median.h"

#include "renderer/reference/CpuRaycaster.h"
#include "renderer/reference/ImageMetrics.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/Scene.h"
#include "server/encode/FrameEncoder.h"
#include "server/encode/ImageFile.h"
#include "server/encode/VideoEncoder.h"
#include "server/service/RenderService.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <memory>
#include <optional>
#include <deque>
#include <tuple>
#include <utility>
#include <sstream>
#include <string>
#include <vector>

namespace glyphcast::tools {
namespace {

constexpr const char* kSynopsis = R"(usage: glyphcast-bench accuracy [options]

Each speed knob, varied alone from the defaults (culling both, HZB cell test, 0.5 px splat
threshold, 15^3 grid, caching on, float positions, lossless, full resolution), against the full-quality
reference (every glyph ray cast: splat threshold 0, no culling, lossless): frame time (render
and read back, encode) and the error of what a viewer gets (PSNR, SSIM, share of pixels that
differ, share off by more than 3/255, largest difference).
The first data set gets every knob from --view (the set framed whole); the splat threshold is
measured again from eight times as far (glyphs of a pixel or two), against the reference there.
The "orbit stream" rows code an orbit (a degree a frame, then a quarter: --orbit-steps), as the interactive
stream would (JPEG q80; H.264 at quality targets; VP9 and AV1 at their real-time settings, their encode times
with decoding), each frame against its own lossless image: bytes a
frame (the mean, key frame included), encode ms, PSNR and SSIM (the medians over the orbit).
Then every data set (--data, repeated; by default a crystal, a dense liquid and a plume over a
slab) from a near view (a typical glyph --near-px wide at the front of the set) and a far one
(--far-px wide at its centre): a few knobs against that view's reference, and a drag (--drag-frames
frames of --drag-step degrees, from a still) as the page's presets send it, every frame as shown
against the reference of its camera, and the still that follows.
Prints Markdown tables.)";

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

using tools::median;

using knobs::fmt;
using knobs::psnrText;
using knobs::Rendered;
using knobs::Row;
using knobs::timeRender;

std::string jsonNumber(double v, const char* format) { return std::isfinite(v) ? fmt(format, v) : std::string("null"); }

std::string rowJson(const Row& r) {
    return "{\"knob\": \"" + r.knob + "\", \"setting\": \"" + r.setting + "\", \"render_ms\": " + fmt("%.3f", r.renderMs) +
           ", \"encode_ms\": " + fmt("%.3f", r.encodeMs) + ", \"bytes\": " + std::to_string(r.bytes) + ", \"psnr_db\": " +
           jsonNumber(r.error.psnr, "%.3f") + ", \"ssim\": " + fmt("%.5f", r.error.ssim) + ", \"differing_share\": " +
           fmt("%.6f", r.error.differingShare) + ", \"visible_share\": " + fmt("%.6f", r.error.visibleShare) +
           ", \"largest\": " + std::to_string(r.error.largest) + "}";
}

// PSNR "null" where exact (JSON has no infinity).
void writeJson(const std::string& path, const std::vector<Row>& rows, const std::vector<knobs::ViewCase>& cases, const std::string& header) {
    std::ofstream out(path);
    out << "{" << header << ",\n  \"rows\": [\n";
    for (std::size_t i = 0; i < rows.size(); ++i) out << "    " << rowJson(rows[i]) << (i + 1 < rows.size() ? "," : "") << "\n";
    out << "  ],\n  \"views\": [\n";
    for (std::size_t i = 0; i < cases.size(); ++i) {
        const knobs::ViewCase& c = cases[i];
        out << "    {\"data\": \"" << c.data << "\", \"view\": \"" << c.view << "\", \"glyph_px\": " << fmt("%.3g", c.frontPx) << ", \"rows\": [";
        for (std::size_t j = 0; j < c.rows.size(); ++j) out << (j ? ", " : "") << rowJson(c.rows[j]);
        out << "],\n     \"drag\": [";
        for (std::size_t j = 0; j < c.motion.size(); ++j) {
            const knobs::MotionRow& m = c.motion[j];
            out << (j ? ", " : "") << "{\"stream\": \"" << m.stream << "\", \"render_ms\": " << fmt("%.3f", m.renderMs) << ", \"encode_ms\": "
                << fmt("%.3f", m.encodeMs) << ", \"bytes\": " << m.bytes << ", \"psnr_db\": " << jsonNumber(m.psnr, "%.3f")
                << ", \"worst_psnr_db\": " << jsonNumber(m.worstPsnr, "%.3f") << ", \"ssim\": " << fmt("%.5f", m.ssim)
                << ", \"last_against_still_db\": " << jsonNumber(m.lastAgainstStill, "%.3f") << "}";
        }
        out << "],\n     \"still\": {\"render_ms\": " << fmt("%.3f", c.stillMs) << ", \"encode_ms\": " << fmt("%.3f", c.stillEncodeMs)
            << ", \"psnr_db\": " << jsonNumber(c.still.psnr, "%.3f") << ", \"pixels_differing\": " << c.stillDiffering << ", \"ties\": " << c.stillTies
            << "}, \"drag_pixels_differing\": " << c.dragDiffering << ", \"drag_ties\": " << c.dragTies << "}" << (i + 1 < cases.size() ? "," : "") << "\n";
    }
    out << "  ]\n}\n";
}

// What the accuracy command line says, checked.
struct AccuracyArgs {
    std::vector<std::string> specs{"synthetic:crack?n=300000", "synthetic:liquid?n=300000", "synthetic:ablation?n=300000"};
    std::string spec, jsonPath, plotPath, viewName = "iso";  // spec: the first
    protocol::ViewName view = protocol::ViewName::Iso;
    int width = 1024, height = 768, frames = 5, device = -1;
    int orbitFrames = 60;  // the stream rows' orbit, a degree a frame
    std::vector<double> orbitSteps{1.0, 0.25};  // degrees a frame: the first with every codec, the rest with the default
    knobs::AcrossOptions across;
    std::vector<std::string> only;  // groups measured (empty: all)
    bool measures(const std::string& group) const { return only.empty() || std::find(only.begin(), only.end(), group) != only.end(); }
};

const char* const kGroups[] = {"render", "grids", "positions", "encoding", "streams", "occlusion", "across", "motion"};

AccuracyArgs readAccuracyArgs(const std::vector<std::string>& args) {
    using tools::CommandLine;
    CommandLine cl("glyphcast-bench accuracy", kSynopsis);
    cl.add()("data", CommandLine::value("SPEC"), "data set, repeated for several (default synthetic:crack, :liquid and :ablation, n=300000 each)")
        ("size", CommandLine::value("WxH"), "image size (default 1024x768)")
        ("view", CommandLine::value("NAME"), "the first set's knobs from front | back | top | side | iso (default iso)")
        ("frames", CommandLine::value("K"), "timed frames per setting after 2 warm-up frames; the median (default 5)")
        ("orbit-frames", CommandLine::value("N"), "frames of the stream rows' orbit, a degree a frame (default 60; 0: no stream rows)")
        ("orbit-steps", CommandLine::value("DEGS"),
         "comma-separated degrees a frame of the stream rows' orbits (default 1,0.25; 0: the camera held): every codec on the first, "
         "JPEG and the default H.264 on the others")
        ("near-px", CommandLine::value("PX"), "a typical glyph's width at the front of the set in the near views (default 30)")
        ("far-px", CommandLine::value("PX"), "a typical glyph's width at the set's centre in the far views (default 1)")
        ("drag-frames", CommandLine::value("N"), "frames of each view's drag (default 16)")
        ("drag-step", CommandLine::value("DEG"), "degrees a frame of the drag (default 2)")
        ("only", CommandLine::value("GROUPS"),
         "comma-separated groups to measure: render, grids, positions, encoding, streams, occlusion (the first set), across, motion "
         "(every set; default all)")
        ("json", CommandLine::value("FILE"), "also write the rows as JSON")
        ("plot", CommandLine::value("FILE.svg"), "also draw frame time against PSNR, a panel a data set")
        ("egl-device", CommandLine::value("N"), "EGL device index");
    cl.parse(args);
    AccuracyArgs a;
    if (const std::vector<std::string> specs = cl.all("data"); !specs.empty()) a.specs = specs;
    a.spec = a.specs.front();
    cl.size("size", 8192, a.width, a.height);
    if (a.width < 8 || a.height < 8) cl.fail("--size needs WxH of at least 8x8");
    a.viewName = cl.get("view", a.viewName);
    const auto view = protocol::parseViewName(a.viewName);
    if (!view) cl.fail("--view must be front, back, top, side or iso");
    a.view = *view;
    a.frames = static_cast<int>(std::clamp(cl.integer("frames", -1000000, 1000000, a.frames), 1l, 1000l));
    a.orbitFrames = static_cast<int>(cl.integer("orbit-frames", 0, 3600, a.orbitFrames));
    if (const std::optional<std::string> steps = cl.get("orbit-steps")) {
        a.orbitSteps.clear();
        std::stringstream list(*steps);
        for (std::string step; std::getline(list, step, ',');) {
            char* end = nullptr;
            const double d = std::strtod(step.c_str(), &end);
            if (step.empty() || *end || !(d >= 0 && d <= 90)) cl.fail("--orbit-steps takes degrees in [0, 90], not " + step);
            a.orbitSteps.push_back(d);
        }
        if (a.orbitSteps.empty()) cl.fail("--orbit-steps needs a step");
    }
    a.across.nearPx = cl.number("near-px", 0.1, 1000, a.across.nearPx);
    a.across.farPx = cl.number("far-px", 0.1, 1000, a.across.farPx);
    a.across.dragFrames = static_cast<int>(cl.integer("drag-frames", 1, 1000, a.across.dragFrames));
    a.across.dragStepDegrees = cl.number("drag-step", 0, 90, a.across.dragStepDegrees);
    for (std::stringstream groups(cl.get("only", "")); groups.good();) {
        std::string g;
        std::getline(groups, g, ',');
        if (g.empty()) continue;
        if (std::find(std::begin(kGroups), std::end(kGroups), g) == std::end(kGroups))
            cl.fail("--only takes render, grids, positions, encoding, streams, occlusion, across and motion, not " + g);
        a.only.push_back(g);
    }
    a.across.width = a.width;
    a.across.height = a.height;
    a.across.frames = a.frames;
    a.across.knobs = a.measures("across");
    a.across.motion = a.measures("motion");
    a.jsonPath = cl.get("json", "");
    a.plotPath = cl.get("plot", "");
    a.device = static_cast<int>(cl.integer("egl-device", 0, 64, a.device));
    return a;
}

// The rows measured so far, and what every measurement needs.
struct Knobs {
    const AccuracyArgs& a;
    const data::ParticleSet& set;
    gl::Scene& scene;
    gl::FrameRenderer& renderer;
    protocol::Camera camera;
    Rendered reference;
    std::vector<Row> rows;

    Rendered render(gl::FrameRenderer& r, gl::Scene& s, const protocol::Camera& c, const gl::FrameSettings& fs) { return timeRender(r, s, c, a.width, a.height, fs, a.frames); }
    Rendered render(const gl::FrameSettings& fs) { return render(renderer, scene, camera, fs); }
    // `shown`: what the viewer sees when it is not the rendered image (decoded, scaled up);
    // `against`: another reference (the far view's).
    void add(std::string knob, std::string setting, const Rendered& r, double encodeMs = 0, std::size_t bytes = 0, const view::Image* shown = nullptr,
             const view::Image* against = nullptr) {
        Row row{std::move(knob), std::move(setting), r.ms, encodeMs, bytes, reference::compareToReference(shown ? *shown : r.image, against ? *against : reference.image)};
        std::fprintf(stderr, "  %-18s %-14s %8.1f ms %6.1f ms  PSNR %s\n", row.knob.c_str(), row.setting.c_str(), row.renderMs, row.encodeMs,
                     psnrText(row.error.psnr).c_str());
        rows.push_back(std::move(row));
    }
};

// Culling, the cell test and the splat threshold (near and far).
void measureRenderKnobs(Knobs& k, const gl::FrameSettings& referenceSettings) {
    const gl::FrameSettings defaults;
    for (protocol::CullingMode m : {protocol::CullingMode::None, protocol::CullingMode::Cell, protocol::CullingMode::Vertex, protocol::CullingMode::Both}) {
        gl::FrameSettings s = defaults;
        s.culling = m;
        k.add("culling", std::string(protocol::cullingModeName(m)), k.render(s));
    }
    gl::FrameSettings queries = defaults;
    queries.cellTest = protocol::CellTestMethod::OcclusionQueries;
    k.add("cell test", "queries", k.render(queries));
    for (float px : {0.0f, 0.5f, 1.0f, 2.0f, 4.0f}) {
        gl::FrameSettings s = defaults;
        s.splatThresholdPx = px;
        k.add("splat threshold", fmt("%g px", px) + (px == defaults.splatThresholdPx ? " (default)" : ""), k.render(s));
    }
    // The same from eight times as far, where glyphs are a pixel or two: splats matter there.
    const protocol::Camera far = protocol::dolly(k.camera, 8.0);
    const Rendered farReference = k.render(k.renderer, k.scene, far, referenceSettings);
    for (float px : {0.5f, 1.0f, 2.0f, 4.0f}) {
        gl::FrameSettings s = defaults;
        s.splatThresholdPx = px;
        k.add("splat threshold, far", fmt("%g px", px) + (px == defaults.splatThresholdPx ? " (default)" : ""), k.render(k.renderer, k.scene, far, s), 0, 0, nullptr, &farReference.image);
    }
}

// Grids of other resolutions, the auto grid shaped to the data, and caching off.
void measureGridsAndCaching(Knobs& k) {
    for (int g : {8, 30}) {
        gl::Scene gridScene(data::ParticleSet(k.set), {g, g, g});
        gl::FrameRenderer r;
        k.add("grid", std::to_string(g) + "^3", k.render(r, gridScene, k.camera, gl::FrameSettings{}));
    }
    const glm::ivec3 shaped = data::GridSpec{true, {15, 15, 15}}.resolve(k.set.centreBounds());
    gl::Scene gridScene(data::ParticleSet(k.set), shaped);
    gl::FrameRenderer r;
    k.add("grid", "auto " + std::to_string(shaped.x) + "x" + std::to_string(shaped.y) + "x" + std::to_string(shaped.z),
          k.render(r, gridScene, k.camera, gl::FrameSettings{}));
    gl::FrameSettings uncached;
    uncached.caching = false;
    k.add("caching", "off", k.render(uncached));
}

struct PositionsReport {
    double floatBytes = 0, quantizedBytes = 0, largestMove = 0;
};

// Quantized positions: what they save and how far they moved the centres.
PositionsReport measurePositions(Knobs& k) {
    PositionsReport p;
    p.floatBytes = k.scene.particles().bytesPerParticle();
    gl::Scene quantized(data::ParticleSet(k.set), {15, 15, 15}, data::PositionStorage::Quantized16);
    p.quantizedBytes = quantized.particles().bytesPerParticle();
    p.largestMove = quantized.quantization().largestErrorInRadii;
    gl::FrameRenderer r;
    k.add("positions", "16-bit", k.render(r, quantized, k.camera, gl::FrameSettings{}));
    gl::FrameSettings s;
    s.caching = false;
    k.add("positions", "16-bit, caching off", k.render(r, quantized, k.camera, s));
    return p;
}

// Encoding the default frame (what a viewer decodes), and rendering it smaller, shown scaled
// up (bilinear, as the page's canvas).
void measureEncodingAndResolution(Knobs& k) {
    encode::FrameEncoder encoder;
    const gl::FrameSettings defaults;
    const Rendered frameDefault = k.render(defaults);
    auto timeEncode = [&](auto encode) {
        std::vector<double> times;
        std::vector<std::uint8_t> bytes;
        for (int f = 0; f < k.a.frames; ++f) {
            const auto t0 = Clock::now();
            bytes = encode();
            times.push_back(msSince(t0));
        }
        return std::pair{median(times), bytes};
    };
    {
        auto [ms, bytes] = timeEncode([&] { return encoder.png(frameDefault.image, 1); });
        const view::Image decoded = encode::decodeImage(bytes);
        k.add("encoding", "PNG level 1", frameDefault, ms, bytes.size(), &decoded);
    }
    for (bool full : {false, true})
        for (int q : {30, 50, 70, 80, 90, 95}) {
            auto [ms, bytes] = timeEncode([&] { return encoder.jpeg(frameDefault.image, q, full); });
            const view::Image decoded = encode::decodeImage(bytes);
            k.add(full ? "JPEG 4:4:4" : "JPEG 4:2:0", "q" + std::to_string(q), frameDefault, ms, bytes.size(), &decoded);
        }
    for (double scale : {0.25, 0.5, 0.75}) {
        const int w = std::max(1, static_cast<int>(std::lround(k.a.width * scale))), h = std::max(1, static_cast<int>(std::lround(k.a.height * scale)));
        gl::FrameRenderer r;
        const Rendered small = timeRender(r, k.scene, k.camera, w, h, defaults, k.a.frames);
        const view::Image shown = reference::resizeBilinear(small.image, k.a.width, k.a.height);
        k.add("resolution scale", fmt("%.2f", scale), small, 0, 0, &shown);
    }
}

// The interactive stream on an orbit, `step` degrees a frame, each frame against its own
// lossless image: JPEG q80 (the default stream) and H.264 at quality targets `crfs` (video's
// bytes depend on the motion, so one held view says nothing). Bytes are the mean a frame,
// key frame included; encode time, PSNR and SSIM the median over the frames.
void measureStreams(Knobs& k, double step, const std::vector<int>& crfs, bool veryfast) {
    struct Stream {
        std::string setting;
        std::optional<int> crf;  // H.264; JPEG q80 without
        std::string preset;
        std::unique_ptr<encode::VideoEncoder> encoder;
        std::unique_ptr<encode::VideoDecoder> decoder;
        std::unique_ptr<encode::CodecTrial> trial;  // another codec, for comparison
        std::deque<view::Image> waiting;             // lossless frames its decoder has not given back
        std::vector<view::Image> decoded;
        std::vector<double> ms;
        std::vector<reference::ImageError> errors;
        std::size_t bytes = 0;
    };
    std::vector<Stream> streams;
    auto add = [&](std::string setting, std::optional<int> crf, std::string preset) {
        Stream s;
        s.setting = std::move(setting);
        s.crf = crf;
        s.preset = std::move(preset);
        if (crf) {
            s.encoder = std::make_unique<encode::VideoEncoder>(k.a.width, k.a.height, encode::VideoOptions{.crf = *crf, .preset = s.preset});
            s.decoder = std::make_unique<encode::VideoDecoder>();
        }
        streams.push_back(std::move(s));
    };
    add("JPEG q80", std::nullopt, "");
    for (int crf : crfs) add("H.264 crf " + std::to_string(crf), crf, "superfast");
    if (veryfast) {
        add("H.264 crf " + std::to_string(crfs.front()) + " veryfast", crfs.front(), "veryfast");
        // The other codecs WebCodecs decodes, at their real-time settings, for comparison: VP9
        // (libvpx, realtime, cpu-used 8) and AV1 (SVT-AV1 preset 12 low delay; libaom realtime).
        using Options = std::vector<std::pair<std::string, std::string>>;
        const std::vector<std::tuple<std::string, std::string, Options>> others = {
            {"VP9 realtime crf 30", "libvpx-vp9", {{"deadline", "realtime"}, {"cpu-used", "8"}, {"lag-in-frames", "0"}, {"row-mt", "1"}, {"crf", "30"}}},
            {"VP9 realtime crf 36", "libvpx-vp9", {{"deadline", "realtime"}, {"cpu-used", "8"}, {"lag-in-frames", "0"}, {"row-mt", "1"}, {"crf", "36"}}},
            {"AV1 SVT p12 crf 30", "libsvtav1", {{"preset", "12"}, {"crf", "30"}, {"svtav1-params", "pred-struct=1:lookahead=0"}}},
            {"AV1 SVT p12 crf 36", "libsvtav1", {{"preset", "12"}, {"crf", "36"}, {"svtav1-params", "pred-struct=1:lookahead=0"}}},
            {"AV1 aom realtime crf 30", "libaom-av1", {{"usage", "realtime"}, {"cpu-used", "8"}, {"lag-in-frames", "0"}, {"row-mt", "1"}, {"crf", "30"}}},
        };
        for (const auto& [setting, encoder, options] : others) {
            if (!encode::encoderAvailable(encoder)) continue;
            add(setting, std::nullopt, "");
            streams.back().trial = std::make_unique<encode::CodecTrial>(encoder, options, k.a.width, k.a.height);
        }
    }
    encode::FrameEncoder jpeg;
    const gl::FrameSettings defaults;
    std::vector<double> renderMs;
    const auto start = Clock::now();
    for (int f = 0; f < k.a.orbitFrames; ++f) {
        const protocol::Camera c = protocol::orbit(k.camera, f * step * 3.14159265358979323846 / 180.0, 0.0);
        const auto t0 = Clock::now();
        k.renderer.render(k.scene, c, k.a.width, k.a.height, defaults);
        const view::Image lossless = k.renderer.read();
        renderMs.push_back(msSince(t0));
        for (Stream& s : streams) {
            view::Image shown;
            const auto e0 = Clock::now();
            if (s.trial) {
                s.bytes += s.trial->encode(lossless, s.decoded);  // decoding included: it cannot be told apart
                s.ms.push_back(msSince(e0));
                s.waiting.push_back(lossless);
                for (const view::Image& d : s.decoded) {
                    s.errors.push_back(reference::compareToReference(d, s.waiting.front()));
                    s.waiting.pop_front();
                }
                s.decoded.clear();
                continue;
            }
            if (s.crf) {
                const encode::VideoPacket p = s.encoder->encode(lossless, start + std::chrono::milliseconds(33 * f));  // as if at 30 frames a second
                s.ms.push_back(msSince(e0));
                s.bytes += p.bytes.size();
                shown = s.decoder->decode(p.bytes, k.a.width, k.a.height);
            } else {
                const std::vector<std::uint8_t> bytes = jpeg.jpeg(lossless, 80);
                s.ms.push_back(msSince(e0));
                s.bytes += bytes.size();
                shown = encode::decodeImage(bytes);
            }
            s.errors.push_back(reference::compareToReference(shown, lossless));
        }
    }
    const std::string knob = "orbit stream, " + fmt("%g", step) + " deg/frame";
    for (Stream& s : streams) {
        if (s.errors.empty()) continue;
        // A codec that holds pictures back: how many it had not given back at the end.
        if (!s.waiting.empty()) s.setting += " (" + std::to_string(s.waiting.size()) + " held back)";
        Row row{knob, s.setting, median(renderMs), median(s.ms), s.bytes / static_cast<std::size_t>(k.a.orbitFrames), {}};
        auto medianOf = [&](auto field) {
            std::vector<double> v;
            for (const reference::ImageError& e : s.errors) v.push_back(static_cast<double>(field(e)));
            return median(v);
        };
        row.error.psnr = medianOf([](const reference::ImageError& e) { return e.psnr; });
        row.error.ssim = medianOf([](const reference::ImageError& e) { return e.ssim; });
        row.error.differingShare = medianOf([](const reference::ImageError& e) { return e.differingShare; });
        row.error.visibleShare = medianOf([](const reference::ImageError& e) { return e.visibleShare; });
        row.error.largest = static_cast<int>(medianOf([](const reference::ImageError& e) { return e.largest; }));
        std::fprintf(stderr, "  %-28s %-22s %6zu B %6.2f ms  PSNR %.1f (against the lossless frame)\n", row.knob.c_str(), row.setting.c_str(), row.bytes,
                     row.encodeMs, row.error.psnr);
        k.rows.push_back(std::move(row));
    }
}

// The stream rows: a degree a frame (a brisk orbit) at a few quality targets, and a slow one.
void measureStreams(Knobs& k) {
    if (k.a.orbitFrames <= 0) return;
    if (!encode::videoAvailable()) {
        std::fprintf(stderr, "  (no video rows: built without libavcodec)\n");
        return;
    }
    const int crf = encode::VideoOptions{}.crf;
    for (std::size_t i = 0; i < k.a.orbitSteps.size(); ++i) {
        if (i == 0) measureStreams(k, k.a.orbitSteps[i], {crf, crf - 3, crf + 5}, true);
        else measureStreams(k, k.a.orbitSteps[i], {crf}, false);
    }
}

// Ambient occlusion against its yardstick: the CPU reference's, sampled with 128 rays a pixel
// against every sphere (renderer/reference/CpuRaycaster.h); plain shading against it too, for
// the error the occlusion is there to remove.
void measureOcclusion(Knobs& k) {
    reference::ReferenceSettings rs;
    rs.splatThresholdPx = 0;
    rs.ambientOcclusion = true;
    const auto t0 = Clock::now();
    const view::Image sampled = reference::renderReference(k.set, k.camera, k.a.width, k.a.height, rs).image;
    std::fprintf(stderr, "  sampled occlusion (CPU reference, %d rays a pixel): %.1f s\n", rs.aoRays, msSince(t0) / 1000);
    gl::FrameSettings plain, occluded;
    occluded.ambientOcclusion = true;
    k.add("ambient occlusion", "off (vs sampled)", k.render(plain), 0, 0, nullptr, &sampled);
    k.add("ambient occlusion", "screen-space", k.render(occluded), 0, 0, nullptr, &sampled);
}

void printAccuracy(const Knobs& k, const PositionsReport& p, const std::string& renderer, const char* date) {
    const AccuracyArgs& a = k.a;
    std::printf("glyphcast-bench accuracy: %s, %zu particles, %dx%d, view %s, %s, %s; median of %d frames\n\n", a.spec.c_str(), k.set.size(), a.width,
                a.height, a.viewName.c_str(), renderer.c_str(), date, a.frames);
    std::printf("| knob | setting | render ms | encode ms | bytes | PSNR dB | SSIM | pixels differing | off by > 3/255 | largest |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Row& r : k.rows)
        std::printf("| %s | %s | %.1f | %s | %s | %s | %.4f | %.2f%% | %.2f%% | %d |\n", r.knob.c_str(), r.setting.c_str(), r.renderMs,
                    r.encodeMs > 0 ? fmt("%.1f", r.encodeMs).c_str() : "", r.bytes ? std::to_string(r.bytes).c_str() : "", psnrText(r.error.psnr).c_str(),
                    r.error.ssim, 100.0 * r.error.differingShare, 100.0 * r.error.visibleShare, r.error.largest);
    if (p.floatBytes > 0)
        std::printf("\nPositions: float %.2f B/particle on the host, 16-bit %.2f (with the lattices); quantizing moved no centre more than "
                    "%.1e of its radius.\n",
                    p.floatBytes, p.quantizedBytes, p.largestMove);
}

// The across table (a few knobs, every set and view) and the drags, with the still after each.
void printAcross(const AccuracyArgs& a, const std::vector<knobs::ViewCase>& cases) {
    if (cases.empty()) return;
    if (a.across.knobs) {
        std::printf("\nEvery data set, near (a typical glyph %g px wide at the set's front) and far (%g px at its centre), %dx%d:\n\n", a.across.nearPx,
                    a.across.farPx, a.width, a.height);
        std::printf("| data | view | knob | setting | render ms | encode ms | bytes | PSNR dB | SSIM | pixels differing | off by > 3/255 | largest |\n");
        std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for (const knobs::ViewCase& c : cases)
            for (const Row& r : c.rows)
                std::printf("| %s | %s | %s | %s | %.1f | %s | %s | %s | %.4f | %.2f%% | %.2f%% | %d |\n", c.data.c_str(), c.view.c_str(), r.knob.c_str(),
                            r.setting.c_str(), r.renderMs, r.encodeMs > 0 ? fmt("%.1f", r.encodeMs).c_str() : "",
                            r.bytes ? std::to_string(r.bytes).c_str() : "", psnrText(r.error.psnr).c_str(), r.error.ssim, 100.0 * r.error.differingShare,
                            100.0 * r.error.visibleShare, r.error.largest);
    }
    if (!a.across.motion) return;
    const double stillDelayMs = static_cast<double>(service::ServiceConfig{}.stillDelay.count());
    std::printf("\nDragging: %d frames of %g degrees about the view's centre from a still, the default culling carried from frame to frame; "
                "every frame as the page shows it (decoded, scaled up) against the reference of its camera (median and worst PSNR, median SSIM), "
                "the last one against the still that follows. Time to the still: the server's %.0f ms wait, then render and PNG.\n\n",
                a.across.dragFrames, a.across.dragStepDegrees, stillDelayMs);
    std::printf("| data | view | while moving | render ms | encode ms | bytes | PSNR dB | worst PSNR | SSIM | last frame against the still, dB |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (const knobs::ViewCase& c : cases) {
        for (const knobs::MotionRow& m : c.motion)
            std::printf("| %s | %s | %s | %.1f | %s | %s | %s | %s | %.4f | %s |\n", c.data.c_str(), c.view.c_str(), m.stream.c_str(), m.renderMs,
                        m.encodeMs > 0 ? fmt("%.1f", m.encodeMs).c_str() : "", m.bytes ? std::to_string(m.bytes).c_str() : "", psnrText(m.psnr).c_str(),
                        psnrText(m.worstPsnr).c_str(), m.ssim, psnrText(m.lastAgainstStill).c_str());
        std::printf("| %s | %s | the still (PNG), %.0f ms after the drag | %.1f | %.1f | | %s | | %.4f | time to the still: %.0f ms |\n", c.data.c_str(),
                    c.view.c_str(), stillDelayMs, c.stillMs, c.stillEncodeMs, psnrText(c.still.psnr).c_str(), c.still.ssim,
                    stillDelayMs + c.stillMs + c.stillEncodeMs);
    }
    std::printf("\nWhere the rendered frames (before coding) and the stills differ from their references at all: pixels, and of those the "
                "ones at the reference's depth (equal-depth ties, where the draw order picks one of two spheres that meet there):\n\n");
    std::printf("| data | view | drag frames: pixels differing | of those, ties | still: pixels differing | of those, ties |\n|---|---|---|---|---|---|\n");
    for (const knobs::ViewCase& c : cases)
        std::printf("| %s | %s | %zu | %zu | %zu | %zu |\n", c.data.c_str(), c.view.c_str(), c.dragDiffering, c.dragTies, c.stillDiffering, c.stillTies);
}

data::ParticleSet loadSet(const std::string& spec) {
    auto opened = data::openSource(spec);
    if (auto* e = std::get_if<data::DataError>(&opened)) throw *e;
    auto& source = *std::get<std::unique_ptr<data::ParticleSource>>(opened);
    data::LoadOptions options;
    std::size_t frame = 0;
    data::applySpecParams(data::parseDataSpec(spec), options, frame);
    auto loaded = data::loadFrame(source, frame, options);
    if (auto* e = std::get_if<data::DataError>(&loaded)) throw *e;
    return std::move(std::get<data::ParticleSet>(loaded));
}

} // namespace

int accuracy(const std::vector<std::string>& args) {
    const auto started = Clock::now();
    const AccuracyArgs a = readAccuracyArgs(args);
    const data::ParticleSet set = loadSet(a.spec);
    const protocol::Camera camera = protocol::namedView(a.view, set.sphereBounds(), static_cast<double>(a.width) / a.height);
    gl::EglContext context(gl::EglOptions{a.device, false});
    gl::FrameRenderer renderer;
    gl::Scene scene(data::ParticleSet(set), {15, 15, 15});
    const gl::FrameSettings referenceSettings = knobs::referenceSettings();
    Knobs k{a, set, scene, renderer, camera, timeRender(renderer, scene, camera, a.width, a.height, referenceSettings, a.frames), {}};
    const bool firstKnobs = a.measures("render") || a.measures("grids") || a.measures("positions") || a.measures("encoding") || a.measures("streams") ||
                            a.measures("occlusion");
    if (firstKnobs) k.add("reference", "all ray cast", k.reference);
    if (a.measures("render")) measureRenderKnobs(k, referenceSettings);
    if (a.measures("grids")) measureGridsAndCaching(k);
    const PositionsReport positions = a.measures("positions") ? measurePositions(k) : PositionsReport{};
    if (a.measures("encoding")) measureEncodingAndResolution(k);
    if (a.measures("streams")) measureStreams(k);
    if (a.measures("occlusion")) measureOcclusion(k);
    std::vector<knobs::ViewCase> cases;
    if (a.across.knobs || a.across.motion)
        for (const std::string& spec : a.specs) {
            const data::ParticleSet other = spec == a.spec ? data::ParticleSet(set) : loadSet(spec);
            for (knobs::ViewCase& c : knobs::measureAcross(spec, other, a.across)) cases.push_back(std::move(c));
        }

    char date[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
    if (firstKnobs) printAccuracy(k, positions, context.renderer(), date);
    else std::printf("glyphcast-bench accuracy: %dx%d, %s, %s; median of %d frames\n", a.width, a.height, context.renderer().c_str(), date, a.frames);
    printAcross(a, cases);
    const double seconds = msSince(started) / 1000.0;
    std::printf("\nThe run took %.0f s.\n", seconds);
    const std::string header = "\"data\": \"" + a.spec + "\", \"particles\": " + std::to_string(set.size()) + ", \"width\": " + std::to_string(a.width) +
                               ", \"height\": " + std::to_string(a.height) + ", \"view\": \"" + a.viewName + "\", \"renderer\": \"" + context.renderer() +
                               "\", \"date\": \"" + date + "\", \"seconds\": " + fmt("%.1f", seconds) + ", \"positions\": {\"float_bytes\": " +
                               fmt("%.3f", positions.floatBytes) + ", \"quantized_bytes\": " + fmt("%.3f", positions.quantizedBytes) +
                               ", \"largest_move_radii\": " + fmt("%.3g", positions.largestMove) + "}";
    if (!a.jsonPath.empty()) writeJson(a.jsonPath, k.rows, cases, header);
    if (!a.plotPath.empty())
        knobs::writePlot(a.plotPath, k.rows, a.spec + ", view " + a.viewName + ", every knob", cases,
                            std::to_string(a.width) + "x" + std::to_string(a.height) + ", " + context.renderer() + ", " + date);
    return 0;
}

} // namespace glyphcast::tools
