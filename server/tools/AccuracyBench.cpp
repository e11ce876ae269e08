// glyphcast-bench accuracy: every speed knob's frame time against its image error. See --help.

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

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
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

Each speed knob, varied alone from the defaults (culling both, HZB cell test, 1 px splat
threshold, 15^3 grid, caching on, float positions, lossless, full resolution), against the full-quality
reference (every glyph ray cast: splat threshold 0, no culling, lossless): frame time (render
and read back, encode) and the error of what a viewer gets (PSNR, SSIM, share of pixels that
differ, share off by more than 3/255, largest difference). The splat threshold is measured
again from eight times as far (glyphs of a pixel or two), against the reference there.
The "orbit stream" rows code an orbit (a degree a frame, then a quarter: --orbit-steps), as the interactive
stream would (JPEG q80; H.264 at quality targets; VP9 and AV1 at their real-time settings, their encode times
with decoding), each frame against its own lossless image: bytes a
frame (the mean, key frame included), encode ms, PSNR and SSIM (the medians over the orbit).
Prints a Markdown table.)";

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

using tools::median;

struct Row {
    std::string knob, setting;
    double renderMs = 0, encodeMs = 0;
    std::size_t bytes = 0;  // encoded frame, when encoded
    reference::ImageError error;
};

struct Rendered {
    double ms = 0;
    view::Image image;
};

// The same camera `frames` times after two warm-up frames (the culling modes then have last
// frame's owners, as while a viewer holds still or moves slowly); render plus read back.
Rendered timeRender(gl::FrameRenderer& renderer, gl::Scene& scene, const protocol::Camera& camera, int w, int h, const gl::FrameSettings& s, int frames) {
    std::vector<double> times;
    Rendered r;
    for (int f = 0; f < frames + 2; ++f) {
        const auto t0 = Clock::now();
        renderer.render(scene, camera, w, h, s);
        r.image = renderer.read();
        if (f >= 2) times.push_back(msSince(t0));
    }
    r.ms = median(times);
    return r;
}

std::string fmt(const char* format, double v) {
    char b[64];
    std::snprintf(b, sizeof b, format, v);
    return b;
}

std::string psnrText(double psnr) { return std::isinf(psnr) ? "exact" : fmt("%.1f", psnr); }

void writeJson(const std::string& path, const std::vector<Row>& rows, const std::string& header) {
    std::ofstream out(path);
    out << "{" << header << ",\n  \"rows\": [\n";
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const Row& r = rows[i];
        out << "    {\"knob\": \"" << r.knob << "\", \"setting\": \"" << r.setting << "\", \"render_ms\": " << r.renderMs
            << ", \"encode_ms\": " << r.encodeMs << ", \"bytes\": " << r.bytes << ", \"psnr_db\": "
            << (std::isinf(r.error.psnr) ? std::string("null") : fmt("%.3f", r.error.psnr)) << ", \"ssim\": " << fmt("%.5f", r.error.ssim)
            << ", \"differing_share\": " << fmt("%.6f", r.error.differingShare) << ", \"visible_share\": " << fmt("%.6f", r.error.visibleShare)
            << ", \"largest\": " << r.error.largest << "}" << (i + 1 < rows.size() ? "," : "") << "\n";
    }
    out << "  ]\n}\n";
}

// Frame time (render + encode) against PSNR, one colour a knob; exact images at the top.
void writePlot(const std::string& path, const std::vector<Row>& rows, const std::string& title) {
    const double W = 860, H = 520, left = 70, right = 200, top = 40, bottom = 60;
    double maxMs = 1;
    for (const Row& r : rows) maxMs = std::max(maxMs, r.renderMs + r.encodeMs);
    maxMs *= 1.08;
    const double minDb = 20, maxDb = 62;  // "exact" is drawn at 60 dB
    auto x = [&](double ms) { return left + (W - left - right) * ms / maxMs; };
    auto y = [&](double db) { return top + (H - top - bottom) * (1.0 - (std::clamp(db, minDb, maxDb) - minDb) / (maxDb - minDb)); };
    static const char* colours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
                                    "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#000000", "#aec7e8"};
    constexpr int kColours = sizeof colours / sizeof colours[0];
    std::map<std::string, int> knobColour;
    for (const Row& r : rows)
        if (!knobColour.count(r.knob)) knobColour[r.knob] = static_cast<int>(knobColour.size()) % kColours;
    std::ofstream out(path);
    out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    out << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    out << "<text x=\"" << left << "\" y=\"22\" font-size=\"14\">" << title << "</text>\n";
    // Axes and grid.
    for (double db = minDb; db <= 60; db += 10) {
        out << "<line x1=\"" << left << "\" x2=\"" << W - right << "\" y1=\"" << y(db) << "\" y2=\"" << y(db) << "\" stroke=\"#ddd\"/>\n";
        out << "<text x=\"" << left - 8 << "\" y=\"" << y(db) + 4 << "\" text-anchor=\"end\">" << (db >= 60 ? "exact" : fmt("%.0f", db)) << "</text>\n";
    }
    const double step = maxMs > 400 ? 100 : maxMs > 200 ? 50 : maxMs > 80 ? 20 : 10;
    for (double ms = 0; ms <= maxMs; ms += step) {
        out << "<line x1=\"" << x(ms) << "\" x2=\"" << x(ms) << "\" y1=\"" << top << "\" y2=\"" << H - bottom << "\" stroke=\"#eee\"/>\n";
        out << "<text x=\"" << x(ms) << "\" y=\"" << H - bottom + 16 << "\" text-anchor=\"middle\">" << fmt("%.0f", ms) << "</text>\n";
    }
    out << "<text x=\"" << (left + W - right) / 2 << "\" y=\"" << H - 18 << "\" text-anchor=\"middle\">frame time, render + encode (ms)</text>\n";
    out << "<text transform=\"translate(18," << (top + H - bottom) / 2 << ") rotate(-90)\" text-anchor=\"middle\">PSNR against the reference (dB)</text>\n";
    for (const Row& r : rows) {
        const double db = std::isinf(r.error.psnr) ? 60.0 : r.error.psnr;
        const char* c = colours[knobColour[r.knob]];
        out << "<circle cx=\"" << x(r.renderMs + r.encodeMs) << "\" cy=\"" << y(db) << "\" r=\"4\" fill=\"" << c << "\"><title>" << r.knob << " "
            << r.setting << ": " << fmt("%.1f", r.renderMs + r.encodeMs) << " ms, " << psnrText(r.error.psnr) << "</title></circle>\n";
        out << "<text x=\"" << x(r.renderMs + r.encodeMs) + 6 << "\" y=\"" << y(db) - 5 << "\" font-size=\"9\" fill=\"" << c << "\">" << r.setting
            << "</text>\n";
    }
    int k = 0;
    for (const auto& [knob, colour] : knobColour) {
        const double ly = top + 14 + 18 * k++;
        out << "<circle cx=\"" << W - right + 20 << "\" cy=\"" << ly - 4 << "\" r=\"5\" fill=\"" << colours[colour] << "\"/>\n";
        out << "<text x=\"" << W - right + 30 << "\" y=\"" << ly << "\">" << knob << "</text>\n";
    }
    out << "</svg>\n";
}

// What the accuracy command line says, checked.
struct AccuracyArgs {
    std::string spec = "synthetic:crack?n=300000", jsonPath, plotPath, viewName = "iso";
    protocol::ViewName view = protocol::ViewName::Iso;
    int width = 1024, height = 768, frames = 5, device = -1;
    int orbitFrames = 60;  // the stream rows' orbit, a degree a frame
    std::vector<double> orbitSteps{1.0, 0.25};  // degrees a frame: the first with every codec, the rest with the default
    std::vector<std::string> only;  // groups measured (empty: all)
    bool measures(const std::string& group) const { return only.empty() || std::find(only.begin(), only.end(), group) != only.end(); }
};

AccuracyArgs readAccuracyArgs(const std::vector<std::string>& args) {
    using tools::CommandLine;
    CommandLine cl("glyphcast-bench accuracy", kSynopsis);
    cl.add()("data", CommandLine::value("SPEC"), "data set (default synthetic:crack?n=300000)")
        ("size", CommandLine::value("WxH"), "image size (default 1024x768)")
        ("view", CommandLine::value("NAME"), "front | back | top | side | iso (default iso)")
        ("frames", CommandLine::value("K"), "timed frames per setting after 2 warm-up frames; the median (default 5)")
        ("orbit-frames", CommandLine::value("N"), "frames of the stream rows' orbit, a degree a frame (default 60; 0: no stream rows)")
        ("orbit-steps", CommandLine::value("DEGS"),
         "comma-separated degrees a frame of the stream rows' orbits (default 1,0.25; 0: the camera held): every codec on the first, "
         "JPEG and the default H.264 on the others")
        ("only", CommandLine::value("GROUPS"), "comma-separated groups to measure: render, grids, positions, encoding, streams, occlusion (default all)")
        ("json", CommandLine::value("FILE"), "also write the rows as JSON")
        ("plot", CommandLine::value("FILE.svg"), "also draw frame time against PSNR")
        ("egl-device", CommandLine::value("N"), "EGL device index");
    cl.parse(args);
    AccuracyArgs a;
    a.spec = cl.get("data", a.spec);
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
    for (std::stringstream groups(cl.get("only", "")); groups.good();) {
        std::string g;
        std::getline(groups, g, ',');
        if (g.empty()) continue;
        if (g != "render" && g != "grids" && g != "positions" && g != "encoding" && g != "streams" && g != "occlusion")
            cl.fail("--only takes render, grids, positions, encoding, streams and occlusion, not " + g);
        a.only.push_back(g);
    }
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
        k.add("splat threshold", fmt("%g px", px), k.render(s));
    }
    // The same from eight times as far, where glyphs are a pixel or two: splats matter there.
    const protocol::Camera far = protocol::dolly(k.camera, 8.0);
    const Rendered farReference = k.render(k.renderer, k.scene, far, referenceSettings);
    for (float px : {0.5f, 1.0f, 2.0f, 4.0f}) {
        gl::FrameSettings s = defaults;
        s.splatThresholdPx = px;
        k.add("splat threshold, far", fmt("%g px", px), k.render(k.renderer, k.scene, far, s), 0, 0, nullptr, &farReference.image);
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
    std::printf("\nPositions: float %.2f B/particle on the host, 16-bit %.2f (with the lattices); quantizing moved no centre more than "
                "%.1e of its radius.\n",
                p.floatBytes, p.quantizedBytes, p.largestMove);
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
    const AccuracyArgs a = readAccuracyArgs(args);
    const data::ParticleSet set = loadSet(a.spec);
    const protocol::Camera camera = protocol::namedView(a.view, set.sphereBounds(), static_cast<double>(a.width) / a.height);
    gl::EglContext context(gl::EglOptions{a.device, false});
    gl::FrameRenderer renderer;
    gl::Scene scene(data::ParticleSet(set), {15, 15, 15});
    gl::FrameSettings referenceSettings;
    referenceSettings.culling = protocol::CullingMode::None;
    referenceSettings.splatThresholdPx = 0.0f;
    Knobs k{a, set, scene, renderer, camera, timeRender(renderer, scene, camera, a.width, a.height, referenceSettings, a.frames), {}};
    k.add("reference", "all ray cast", k.reference);
    if (a.measures("render")) measureRenderKnobs(k, referenceSettings);
    if (a.measures("grids")) measureGridsAndCaching(k);
    const PositionsReport positions = a.measures("positions") ? measurePositions(k) : PositionsReport{};
    if (a.measures("encoding")) measureEncodingAndResolution(k);
    if (a.measures("streams")) measureStreams(k);
    if (a.measures("occlusion")) measureOcclusion(k);

    char date[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
    printAccuracy(k, positions, context.renderer(), date);
    const std::string header = "\"data\": \"" + a.spec + "\", \"particles\": " + std::to_string(set.size()) + ", \"width\": " + std::to_string(a.width) +
                               ", \"height\": " + std::to_string(a.height) + ", \"view\": \"" + a.viewName + "\", \"renderer\": \"" + context.renderer() +
                               "\", \"date\": \"" + date + "\", \"positions\": {\"float_bytes\": " + fmt("%.3f", positions.floatBytes) +
                               ", \"quantized_bytes\": " + fmt("%.3f", positions.quantizedBytes) + ", \"largest_move_radii\": " +
                               fmt("%.3g", positions.largestMove) + "}";
    if (!a.jsonPath.empty()) writeJson(a.jsonPath, k.rows, header);
    if (!a.plotPath.empty())
        writePlot(a.plotPath, k.rows, a.spec + ", " + std::to_string(a.width) + "x" + std::to_string(a.height) + ", " + context.renderer() + ", " + date);
    return 0;
}

} // namespace glyphcast::tools