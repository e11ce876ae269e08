// glyphcast-bench accuracy: every speed knob's frame time against its image error. See kUsage.

#include "server/tools/Bench.h"
#include "server/tools/Median.h"

#include "renderer/ImageMetrics.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/Scene.h"
#include "server/encode/FrameEncoder.h"
#include "server/encode/ImageFile.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace glyphcast::bench {
namespace {

constexpr const char* kUsage = R"(usage: glyphcast-bench accuracy [options]

Each speed knob, varied alone from the defaults (culling both, HZB cell test, 1 px splat
threshold, 15^3 grid, caching on, float positions, lossless, full resolution), against the full-quality
reference (every glyph ray cast: splat threshold 0, no culling, lossless): frame time (render
and read back, encode) and the error of what a viewer gets (PSNR, SSIM, share of pixels that
differ, share off by more than 3/255, largest difference). The splat threshold is measured
again from eight times as far (glyphs of a pixel or two), against the reference there.
Prints a Markdown table.

  --data SPEC      data set (default synthetic:crack?n=300000)
  --size WxH       image size (default 1024x768)
  --view NAME      front | back | top | side | iso (default iso)
  --frames K       timed frames per setting after 2 warm-up frames; the median (default 5)
  --json FILE      also write the rows as JSON
  --plot FILE.svg  also draw frame time against PSNR
  --egl-device N   EGL device index
)";

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

using tools::median;

struct Row {
    std::string knob, setting;
    double renderMs = 0, encodeMs = 0;
    std::size_t bytes = 0;  // encoded frame, when encoded
    ImageError error;
};

struct Rendered {
    double ms = 0;
    Image image;
};

// The same camera `frames` times after two warm-up frames (the culling modes then have last
// frame's owners, as while a viewer holds still or moves slowly); render plus read back.
Rendered timeRender(FrameRenderer& renderer, Scene& scene, const Camera& camera, int w, int h, const FrameSettings& s, int frames) {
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

} // namespace

int accuracy(const std::vector<std::string>& args) {
    std::string spec = "synthetic:crack?n=300000", jsonPath, plotPath, viewName = "iso";
    int width = 1024, height = 768, frames = 5, device = -1;
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        auto value = [&]() -> const std::string& {
            if (i + 1 >= args.size()) {
                std::fprintf(stderr, "glyphcast-bench accuracy: %s needs a value\n", a.c_str());
                std::exit(2);
            }
            return args[++i];
        };
        if (a == "--help" || a == "-h") {
            std::fputs(kUsage, stdout);
            return 0;
        } else if (a == "--data") spec = value();
        else if (a == "--size") {
            if (std::sscanf(value().c_str(), "%dx%d", &width, &height) != 2 || width < 8 || height < 8 || width > 8192 || height > 8192) {
                std::fprintf(stderr, "glyphcast-bench accuracy: --size needs WxH\n");
                return 2;
            }
        } else if (a == "--view") viewName = value();
        else if (a == "--frames") frames = std::clamp(std::atoi(value().c_str()), 1, 1000);
        else if (a == "--json") jsonPath = value();
        else if (a == "--plot") plotPath = value();
        else if (a == "--egl-device") device = std::atoi(value().c_str());
        else {
            std::fprintf(stderr, "glyphcast-bench accuracy: unknown option %s\n%s", a.c_str(), kUsage);
            return 2;
        }
    }
    const auto view = parseViewName(viewName);
    if (!view) {
        std::fprintf(stderr, "glyphcast-bench accuracy: --view must be front, back, top, side or iso\n");
        return 2;
    }
    auto opened = openSource(spec);
    if (auto* e = std::get_if<DataError>(&opened)) throw *e;
    auto& source = *std::get<std::unique_ptr<ParticleSource>>(opened);
    LoadOptions options;
    std::size_t frame = 0;
    applySpecParams(parseDataSpec(spec), options, frame);
    auto loaded = loadFrame(source, frame, options);
    if (auto* e = std::get_if<DataError>(&loaded)) throw *e;
    const ParticleSet set = std::move(std::get<ParticleSet>(loaded));
    const Camera camera = namedView(*view, set.sphereBounds(), static_cast<double>(width) / height);

    EglContext context(EglOptions{device, false});
    FrameRenderer renderer;
    FrameEncoder encoder;
    Scene scene(ParticleSet(set), {15, 15, 15});

    FrameSettings referenceSettings;
    referenceSettings.culling = CullingMode::None;
    referenceSettings.splatThresholdPx = 0.0f;
    const Rendered reference = timeRender(renderer, scene, camera, width, height, referenceSettings, frames);
    const FrameSettings defaults;
    std::vector<Row> rows;
    // `shown`: what the viewer sees when it is not the rendered image (decoded, scaled up);
    // `against`: another reference (the far view's).
    auto add = [&](std::string knob, std::string setting, const Rendered& r, double encodeMs = 0, std::size_t bytes = 0, const Image* shown = nullptr,
                   const Image* against = nullptr) {
        Row row{std::move(knob), std::move(setting), r.ms, encodeMs, bytes, compareToReference(shown ? *shown : r.image, against ? *against : reference.image)};
        std::fprintf(stderr, "  %-18s %-14s %8.1f ms %6.1f ms  PSNR %s\n", row.knob.c_str(), row.setting.c_str(), row.renderMs, row.encodeMs,
                     psnrText(row.error.psnr).c_str());
        rows.push_back(std::move(row));
    };
    add("reference", "all ray cast", reference);

    for (CullingMode m : {CullingMode::None, CullingMode::Cell, CullingMode::Vertex, CullingMode::Both}) {
        FrameSettings s = defaults;
        s.culling = m;
        add("culling", std::string(cullingModeName(m)), timeRender(renderer, scene, camera, width, height, s, frames));
    }
    {
        FrameSettings s = defaults;
        s.cellTest = CellTestMethod::OcclusionQueries;
        add("cell test", "queries", timeRender(renderer, scene, camera, width, height, s, frames));
    }
    for (float px : {0.0f, 0.5f, 1.0f, 2.0f, 4.0f}) {
        FrameSettings s = defaults;
        s.splatThresholdPx = px;
        add("splat threshold", fmt("%g px", px), timeRender(renderer, scene, camera, width, height, s, frames));
    }
    {
        // The same from eight times as far, where glyphs are a pixel or two: splats matter there.
        const Camera far = dolly(camera, 8.0);
        const Rendered farReference = timeRender(renderer, scene, far, width, height, referenceSettings, frames);
        for (float px : {0.5f, 1.0f, 2.0f, 4.0f}) {
            FrameSettings s = defaults;
            s.splatThresholdPx = px;
            add("splat threshold, far", fmt("%g px", px), timeRender(renderer, scene, far, width, height, s, frames), 0, 0, nullptr, &farReference.image);
        }
    }
    for (int g : {8, 30}) {
        Scene gridScene(ParticleSet(set), {g, g, g});
        FrameRenderer r;
        add("grid", std::to_string(g) + "^3", timeRender(r, gridScene, camera, width, height, defaults, frames));
    }
    {
        const glm::ivec3 shaped = GridSpec{true, {15, 15, 15}}.resolve(set.centreBounds());
        Scene gridScene(ParticleSet(set), shaped);
        FrameRenderer r;
        add("grid", "auto " + std::to_string(shaped.x) + "x" + std::to_string(shaped.y) + "x" + std::to_string(shaped.z),
            timeRender(r, gridScene, camera, width, height, defaults, frames));
    }
    {
        FrameSettings s = defaults;
        s.caching = false;
        add("caching", "off", timeRender(renderer, scene, camera, width, height, s, frames));
    }
    // Quantized positions: what they save and how far they moved the centres, reported below.
    double floatBytes = scene.particles().bytesPerParticle(), quantizedBytes = 0, largestMove = 0;
    {
        Scene quantized(ParticleSet(set), {15, 15, 15}, PositionStorage::Quantized16);
        quantizedBytes = quantized.particles().bytesPerParticle();
        largestMove = quantized.quantization().largestErrorInRadii;
        FrameRenderer r;
        add("positions", "16-bit", timeRender(r, quantized, camera, width, height, defaults, frames));
        FrameSettings s = defaults;
        s.caching = false;
        add("positions", "16-bit, caching off", timeRender(r, quantized, camera, width, height, s, frames));
    }
    // Encoding, of the default frame: what a viewer decodes.
    const Rendered frameDefault = timeRender(renderer, scene, camera, width, height, defaults, frames);
    auto timeEncode = [&](auto encode) {
        std::vector<double> times;
        std::vector<std::uint8_t> bytes;
        for (int f = 0; f < frames; ++f) {
            const auto t0 = Clock::now();
            bytes = encode();
            times.push_back(msSince(t0));
        }
        return std::pair{median(times), bytes};
    };
    {
        auto [ms, bytes] = timeEncode([&] { return encoder.png(frameDefault.image, 1); });
        const Image decoded = decodeImage(bytes);
        add("encoding", "PNG level 1", frameDefault, ms, bytes.size(), &decoded);
    }
    for (bool full : {false, true})
        for (int q : {30, 50, 70, 80, 90, 95}) {
            auto [ms, bytes] = timeEncode([&] { return encoder.jpeg(frameDefault.image, q, full); });
            const Image decoded = decodeImage(bytes);
            add(full ? "JPEG 4:4:4" : "JPEG 4:2:0", "q" + std::to_string(q), frameDefault, ms, bytes.size(), &decoded);
        }
    // Interactive resolution: rendered smaller, shown scaled up (bilinear, as the page's canvas).
    for (double scale : {0.25, 0.5, 0.75}) {
        const int w = std::max(1, static_cast<int>(std::lround(width * scale))), h = std::max(1, static_cast<int>(std::lround(height * scale)));
        FrameRenderer r;
        const Rendered small = timeRender(r, scene, camera, w, h, defaults, frames);
        const Image shown = resizeBilinear(small.image, width, height);
        add("resolution scale", fmt("%.2f", scale), small, 0, 0, &shown);
    }

    char date[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
    std::printf("glyphcast-bench accuracy: %s, %zu particles, %dx%d, view %s, %s, %s; median of %d frames\n\n", spec.c_str(), set.size(), width,
                height, viewName.c_str(), context.renderer().c_str(), date, frames);
    std::printf("| knob | setting | render ms | encode ms | bytes | PSNR dB | SSIM | pixels differing | off by > 3/255 | largest |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Row& r : rows)
        std::printf("| %s | %s | %.1f | %s | %s | %s | %.4f | %.2f%% | %.2f%% | %d |\n", r.knob.c_str(), r.setting.c_str(), r.renderMs,
                    r.encodeMs > 0 ? fmt("%.1f", r.encodeMs).c_str() : "", r.bytes ? std::to_string(r.bytes).c_str() : "", psnrText(r.error.psnr).c_str(),
                    r.error.ssim, 100.0 * r.error.differingShare, 100.0 * r.error.visibleShare, r.error.largest);
    std::printf("\nPositions: float %.2f B/particle on the host, 16-bit %.2f (with the lattices); quantizing moved no centre more than "
                "%.1e of its radius.\n",
                floatBytes, quantizedBytes, largestMove);
    const std::string header = "\"data\": \"" + spec + "\", \"particles\": " + std::to_string(set.size()) + ", \"width\": " + std::to_string(width) +
                               ", \"height\": " + std::to_string(height) + ", \"view\": \"" + viewName + "\", \"renderer\": \"" + context.renderer() +
                               "\", \"date\": \"" + date + "\", \"positions\": {\"float_bytes\": " + fmt("%.3f", floatBytes) +
                               ", \"quantized_bytes\": " + fmt("%.3f", quantizedBytes) + ", \"largest_move_radii\": " + fmt("%.3g", largestMove) + "}";
    if (!jsonPath.empty()) writeJson(jsonPath, rows, header);
    if (!plotPath.empty())
        writePlot(plotPath, rows, spec + ", " + std::to_string(width) + "x" + std::to_string(height) + ", " + context.renderer() + ", " + date);
    return 0;
}

} // namespace glyphcast::bench
