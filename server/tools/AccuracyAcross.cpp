// glyphcast-bench accuracy across data sets and views, and with the camera moving: for each set
// a near view (glyphs of tens of pixels at the front) and a far one (a pixel or two), a few
// knobs against that view's full-quality reference, and a drag as a viewer sees it.

#include "server/tools/Accuracy.h"
#include "server/tools/Median.h"

#include "renderer/reference/CpuRaycaster.h"
#include "renderer/reference/ImageMetrics.h"
#include "server/encode/FrameEncoder.h"
#include "server/encode/ImageFile.h"
#include "server/encode/VideoEncoder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>

namespace glyphcast::tools::knobs {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

constexpr double kPi = 3.14159265358979323846;

// What the page asks for while the camera moves (web_client/index.html's quality presets) and
// what the server then sends: JPEG at the preset's quality and scale, or its H.264 stream.
struct Preset {
    std::string name;
    int quality = 80;    // JPEG; 0: H.264 at its default quality target
    double scale = 1.0;  // of the full resolution
    bool lossless = false;  // the rendered frame itself, before any coding
};

std::vector<Preset> presets() {
    std::vector<Preset> p{{"rendered, before coding", 0, 1.0, true}, {"JPEG q80 (balanced)", 80, 1.0, false}, {"JPEG q60, half scale (fast)", 60, 0.5, false}};
    if (encode::videoAvailable()) p.push_back({"H.264 crf " + std::to_string(encode::VideoOptions{}.crf), 0, 1.0, false});
    return p;
}

// Pixels of `got` whose colour differs from `want`'s, and of those the ones at the same depth
// (within float rounding): ties between spheres that meet there.
struct Ties {
    std::size_t differing = 0, ties = 0;
};
Ties countTies(const view::Image& got, const view::Image& want) {
    Ties t;
    for (std::size_t i = 0; i < want.viewDepth.size() && i < got.viewDepth.size(); ++i) {
        if (got.rgba[4 * i] == want.rgba[4 * i] && got.rgba[4 * i + 1] == want.rgba[4 * i + 1] && got.rgba[4 * i + 2] == want.rgba[4 * i + 2]) continue;
        ++t.differing;
        const float a = got.viewDepth[i], b = want.viewDepth[i];
        if (std::isfinite(a) && std::isfinite(b) && std::abs(a - b) <= 1e-5f * std::min(a, b)) ++t.ties;
    }
    return t;
}

// A drag through `cameras` from a still at the first (so the culling starts from a still's
// owners, as a viewer's drag does), rendered once at `scale` and coded as each of `presets`
// (all of that scale) says, each frame as shown (decoded, scaled up as the page's canvas)
// against `references` (its camera's, read with depth; the first unused); then the still at
// the last camera.
struct Drag {
    std::vector<MotionRow> rows;  // one a preset
    Rendered still;
    Ties frames;  // the rendered frames against their references, summed
};
Drag drag(gl::Scene& scene, const std::vector<protocol::Camera>& cameras, const std::vector<view::Image>& references, const std::vector<Preset>& presets,
          double scale, const AcrossOptions& o) {
    const int w = std::max(1, static_cast<int>(std::lround(o.width * scale)));
    const int h = std::max(1, static_cast<int>(std::lround(o.height * scale)));
    gl::FrameRenderer full, small;  // the server keeps a renderer a size and a history a viewer
    gl::FrameRenderer& moving = scale == 1.0 ? full : small;
    gl::ViewHistory history;
    const gl::FrameSettings defaults;
    full.render(scene, cameras.front(), o.width, o.height, defaults, history);  // the still before the drag
    // What each preset codes with, and what it measured.
    struct Coder {
        const Preset* preset;
        std::unique_ptr<encode::VideoEncoder> video;
        std::unique_ptr<encode::VideoDecoder> decoder;
        std::vector<double> encodeMs, psnr, ssim;
        std::size_t bytes = 0;
        view::Image lastShown;
    };
    std::vector<Coder> coders;
    for (const Preset& p : presets) {
        Coder c{&p, nullptr, nullptr, {}, {}, {}, 0, {}};
        if (!p.lossless && p.quality == 0) {
            c.video = std::make_unique<encode::VideoEncoder>(w, h);
            c.decoder = std::make_unique<encode::VideoDecoder>();
        }
        coders.push_back(std::move(c));
    }
    encode::FrameEncoder jpeg;
    std::vector<double> renderMs;
    Drag d;
    const auto start = Clock::now();
    for (std::size_t f = 1; f < cameras.size(); ++f) {
        const auto t0 = Clock::now();
        moving.render(scene, cameras[f], w, h, defaults, history);
        const view::Image image = moving.read();
        renderMs.push_back(msSince(t0));
        if (scale == 1.0) {  // where the rendered frame differs from the reference (untimed)
            const Ties t = countTies(moving.read(true), references[f]);
            d.frames.differing += t.differing;
            d.frames.ties += t.ties;
        }
        for (Coder& c : coders) {
            view::Image shown;
            const auto e0 = Clock::now();
            if (c.preset->lossless) {
                shown = image;
            } else if (c.video) {
                const encode::VideoPacket p = c.video->encode(image, start + std::chrono::milliseconds(33 * static_cast<int>(f)));  // as at 30 frames a second
                c.encodeMs.push_back(msSince(e0));
                c.bytes += p.bytes.size();
                shown = c.decoder->decode(p.bytes, w, h);
            } else {
                const std::vector<std::uint8_t> coded = jpeg.jpeg(image, c.preset->quality);
                c.encodeMs.push_back(msSince(e0));
                c.bytes += coded.size();
                shown = encode::decodeImage(coded);
            }
            if (shown.width != o.width || shown.height != o.height) shown = reference::resizeBilinear(shown, o.width, o.height);
            const reference::ImageError e = reference::compareToReference(shown, references[f]);
            c.psnr.push_back(e.psnr);  // +inf where exact: the median and the minimum take it as it is
            c.ssim.push_back(e.ssim);
            c.lastShown = std::move(shown);
        }
    }
    // The still that follows: full resolution, lossless, the viewer's history carried on.
    const auto t0 = Clock::now();
    full.render(scene, cameras.back(), o.width, o.height, defaults, history);
    d.still.image = full.read(true);
    d.still.ms = msSince(t0);
    for (const Coder& c : coders) {
        MotionRow row;
        row.stream = c.preset->name;
        row.renderMs = median(renderMs);
        row.encodeMs = median(c.encodeMs);
        row.bytes = cameras.size() > 1 ? c.bytes / (cameras.size() - 1) : 0;
        row.psnr = median(c.psnr);
        row.worstPsnr = *std::min_element(c.psnr.begin(), c.psnr.end());
        row.ssim = median(c.ssim);
        row.lastAgainstStill = reference::compareToReference(c.lastShown, d.still.image).psnr;
        d.rows.push_back(std::move(row));
    }
    return d;
}

void printCase(const ViewCase& c) {
    for (const Row& r : c.rows)
        std::fprintf(stderr, "  %-10s %-5s %-22s %-18s %8.1f ms  PSNR %s\n", c.data.c_str(), c.view.c_str(), r.knob.c_str(), r.setting.c_str(), r.renderMs,
                     psnrText(r.error.psnr).c_str());
}

} // namespace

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

gl::FrameSettings referenceSettings() {
    gl::FrameSettings s;
    s.culling = protocol::CullingMode::None;
    s.splatThresholdPx = 0.0f;
    return s;
}

protocol::Camera glyphView(const protocol::Camera& framed, const protocol::Box3& sphereBounds, double radius, int height, double px, bool front) {
    const glm::dvec3 centre = 0.5 * (sphereBounds.lo + sphereBounds.hi);
    const double reach = 0.5 * glm::length(sphereBounds.hi - sphereBounds.lo);  // the bounding sphere's radius
    // A glyph of radius r at distance D is r H / (D tan(fov / 2)) pixels wide.
    const double atDistance = radius * height / (px * std::tan(0.5 * framed.fovYDegrees * kPi / 180.0));
    const double distance = front ? reach + atDistance : std::max(atDistance, 1.05 * reach);
    protocol::Camera c = framed;
    c.target = centre;
    c.eye = centre + glm::normalize(framed.eye - framed.target) * distance;
    return c;
}

std::vector<ViewCase> measureAcross(const std::string& spec, const data::ParticleSet& set, const AcrossOptions& o) {
    gl::Scene scene(data::ParticleSet(set), {15, 15, 15});
    const protocol::Box3 bounds = set.sphereBounds();
    const protocol::Camera framed = protocol::namedView(protocol::ViewName::Iso, bounds, static_cast<double>(o.width) / o.height);
    gl::FrameRenderer renderer, referenceRenderer;
    const gl::FrameSettings defaults, reference = referenceSettings();
    std::vector<ViewCase> out;
    for (bool near : {true, false}) {
        ViewCase c;
        c.data = spec;
        c.view = near ? "near" : "far";
        c.frontPx = near ? o.nearPx : o.farPx;
        const protocol::Camera camera = glyphView(framed, bounds, scene.typicalRadius(), o.height, c.frontPx, near);
        auto render = [&](gl::FrameRenderer& r, gl::Scene& s, const gl::FrameSettings& fs) { return timeRender(r, s, camera, o.width, o.height, fs, o.frames); };
        const Rendered ref = render(referenceRenderer, scene, reference);
        auto add = [&](std::string knob, std::string setting, const Rendered& r, double encodeMs = 0, std::size_t bytes = 0, const view::Image* shown = nullptr,
                       const view::Image* against = nullptr) {
            c.rows.push_back(Row{std::move(knob), std::move(setting), r.ms, encodeMs, bytes,
                                 reference::compareToReference(shown ? *shown : r.image, against ? *against : ref.image)});
        };
        add("reference", "all ray cast", ref);
        if (o.knobs) {
            gl::FrameSettings unculled;
            unculled.culling = protocol::CullingMode::None;
            add("culling", "none", render(renderer, scene, unculled));
            // The other engine: the CPU ray caster (docs/RENDERING.md, "The CPU renderer"), on the
            // same scene and on a host scene of 16-bit positions, as a server without a GPU holds it.
            {
                gl::FrameRenderer cpu(protocol::RendererKind::Cpu);
                add("renderer", "cpu ray caster", render(cpu, scene, defaults));
                gl::Scene host(data::ParticleSet(set), {15, 15, 15}, data::PositionStorage::Quantized16, 0, true, gl::Residency::Host);
                add("renderer", "cpu, 16-bit positions", render(cpu, host, defaults));
            }
            // The default frame, rendered once: its splat row, and what is coded and compared below.
            const Rendered frame = render(renderer, scene, defaults);
            for (float px : {0.0f, 0.5f, 1.0f, 2.0f}) {
                gl::FrameSettings s;
                s.splatThresholdPx = px;
                const bool isDefault = px == defaults.splatThresholdPx;
                add("splat threshold", fmt("%g px", px) + (isDefault ? " (default)" : ""), isDefault ? frame : render(renderer, scene, s));
            }
            {
                gl::Scene quantized(data::ParticleSet(set), {15, 15, 15}, data::PositionStorage::Quantized16);
                gl::FrameRenderer r;
                add("positions", "16-bit", render(r, quantized, defaults));
            }
            // The default frame coded as the interactive stream's JPEG, and at the fast preset.
            encode::FrameEncoder encoder;
            for (int q : {80, 95}) {
                const auto t0 = Clock::now();
                const std::vector<std::uint8_t> bytes = encoder.jpeg(frame.image, q);
                const double ms = msSince(t0);
                const view::Image decoded = encode::decodeImage(bytes);
                add("JPEG 4:2:0", "q" + std::to_string(q), frame, ms, bytes.size(), &decoded);
            }
            {
                gl::FrameRenderer r;
                const int w = o.width / 2, h = o.height / 2;
                const Rendered half = timeRender(r, scene, camera, w, h, defaults, o.frames);
                const view::Image shown = reference::resizeBilinear(encode::decodeImage(encoder.jpeg(half.image, 60)), o.width, o.height);
                add("resolution scale", "0.50, JPEG q60", half, 0, 0, &shown);
            }
            // Ambient occlusion against its yardstick, the CPU reference's sampled occlusion
            // (128 rays a pixel), and plain shading against it: the error the estimate removes.
            {
                reference::ReferenceSettings rs;
                rs.splatThresholdPx = 0;
                rs.ambientOcclusion = true;
                const view::Image sampled = reference::renderReference(set, camera, o.width, o.height, rs).image;
                gl::FrameSettings occluded = defaults;
                occluded.ambientOcclusion = true;
                add("ambient occlusion", "off (vs sampled)", frame, 0, 0, nullptr, &sampled);
                add("ambient occlusion", "screen-space", render(renderer, scene, occluded), 0, 0, nullptr, &sampled);
            }
            // A clip plane through the centre, spheres kept or removed by their centres and cut
            // open, against the reference with the same clip: what the culling does to a
            // clipped frame. Cut open, overlapping spheres' caps lie in one plane: at equal
            // depth the draw order decides (a tie), which differs between the two.
            gl::FrameSettings clipped = defaults, clippedReference = reference;
            // The plane faces the eye: the near half goes, the cut face shows.
            protocol::ClipPlane plane;
            plane.normal = glm::normalize(camera.eye - camera.target);
            plane.offset = glm::dot(plane.normal, camera.target);
            for (bool cap : {false, true}) {
                clipped.clip.plane = plane;
                clipped.clip.cap = cap;
                clippedReference.clip = clipped.clip;
                const Rendered clipRef = render(referenceRenderer, scene, clippedReference);
                add("clipping", cap ? "plane, capped" : "plane, whole spheres", render(renderer, scene, clipped), 0, 0, nullptr, &clipRef.image);
            }
        }
        if (o.motion) {
            std::vector<protocol::Camera> cameras;
            std::vector<view::Image> references;
            for (int f = 0; f <= o.dragFrames; ++f) {
                cameras.push_back(protocol::orbit(camera, f * o.dragStepDegrees * kPi / 180.0, 0.0));
                referenceRenderer.render(scene, cameras.back(), o.width, o.height, reference);
                references.push_back(f == 0 ? view::Image{} : referenceRenderer.read(true));
            }
            // The presets of one scale share one drag's frames (the full-resolution ones; the fast
            // one renders its own); the still and the ties are the full-resolution drag's.
            const std::vector<Preset> all = presets();
            std::vector<double> scales;
            for (const Preset& p : all)
                if (std::find(scales.begin(), scales.end(), p.scale) == scales.end()) scales.push_back(p.scale);
            for (double scale : scales) {
                std::vector<Preset> group;
                for (const Preset& p : all)
                    if (p.scale == scale) group.push_back(p);
                if (group.empty()) continue;
                const Drag d = drag(scene, cameras, references, group, scale, o);
                for (const MotionRow& row : d.rows) {
                    c.motion.push_back(row);
                    std::fprintf(stderr, "  %-10s %-5s drag, %-28s %6.1f + %5.1f ms  PSNR %s (worst %s), last frame against the still %s\n", c.data.c_str(),
                                 c.view.c_str(), row.stream.c_str(), row.renderMs, row.encodeMs, psnrText(row.psnr).c_str(), psnrText(row.worstPsnr).c_str(),
                                 psnrText(row.lastAgainstStill).c_str());
                }
                if (scale != 1.0) continue;
                c.stillMs = d.still.ms;
                encode::FrameEncoder encoder;
                const auto t0 = Clock::now();
                (void)encoder.png(d.still.image, 1);
                c.stillEncodeMs = msSince(t0);
                c.still = reference::compareToReference(d.still.image, references.back());
                const Ties still = countTies(d.still.image, references.back());
                c.stillDiffering = still.differing;
                c.stillTies = still.ties;
                c.dragDiffering = d.frames.differing;
                c.dragTies = d.frames.ties;
            }
        }
        printCase(c);
        out.push_back(std::move(c));
    }
    return out;
}

void writePlot(const std::string& path, const std::vector<Row>& first, const std::string& firstTitle, const std::vector<ViewCase>& cases,
               const std::string& title) {
    // The panels: the first set's knobs, then one a data set (its views and drags together).
    struct Point {
        std::string knob, label;
        double ms, db;
        bool hollow = false, square = false;
    };
    struct Panel {
        std::string title;
        std::vector<Point> points;
    };
    std::vector<Panel> panels;
    auto dbOf = [](double psnr) { return std::isinf(psnr) ? 60.0 : psnr; };
    if (!first.empty()) {
        Panel p{firstTitle, {}};
        for (const Row& r : first) p.points.push_back({r.knob, r.setting, r.renderMs + r.encodeMs, dbOf(r.error.psnr)});
        panels.push_back(std::move(p));
    }
    for (const ViewCase& c : cases) {
        if (panels.size() == (first.empty() ? 0u : 1u) || panels.back().title != c.data) panels.push_back({c.data, {}});
        Panel& p = panels.back();
        const bool far = c.view == "far";
        for (const Row& r : c.rows) p.points.push_back({r.knob, c.view + " " + r.setting, r.renderMs + r.encodeMs, dbOf(r.error.psnr), far});
        for (const MotionRow& m : c.motion) p.points.push_back({"drag", c.view + " " + m.stream, m.renderMs + m.encodeMs, dbOf(m.psnr), far, true});
    }
    const double panelW = 580, panelH = 380, left = 80, right = 20, top = 50, bottom = 50, legendW = 190;
    const int columns = 2;
    const int rowsOfPanels = static_cast<int>((panels.size() + columns - 1) / columns);
    const double W = columns * panelW + legendW, H = rowsOfPanels * panelH + 30;
    static const char* colours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf",
                                    "#000000", "#aec7e8", "#98df8a", "#ff9896", "#c5b0d5", "#c49c94", "#f7b6d2", "#dbdb8d", "#9edae5", "#393b79"};
    constexpr int kColours = sizeof colours / sizeof colours[0];
    std::map<std::string, int> knobColour;
    for (const Panel& p : panels)
        for (const Point& pt : p.points)
            if (!knobColour.count(pt.knob)) knobColour[pt.knob] = static_cast<int>(knobColour.size()) % kColours;
    std::ofstream out(path);
    out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
    out << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    out << "<text x=\"10\" y=\"20\" font-size=\"14\">" << title << "</text>\n";
    // PSNR from 15 dB up; 60 dB and over (a few pixels off) are drawn with the exact images.
    const double minDb = 15, maxDb = 62;
    for (std::size_t i = 0; i < panels.size(); ++i) {
        const Panel& p = panels[i];
        const double ox = static_cast<double>(i % columns) * panelW, oy = 30 + static_cast<double>(i / columns) * panelH;
        // Frame time on a log scale: the references take ten times what the culled frames do.
        double lo = 1e9, hi = 1;
        for (const Point& pt : p.points) {
            lo = std::min(lo, pt.ms);
            hi = std::max(hi, pt.ms);
        }
        const double logLo = std::log10(std::max(1.0, lo * 0.8)), logHi = std::log10(hi * 1.25);
        auto x = [&](double ms) { return ox + left + (panelW - left - right) * (std::log10(std::max(ms, 1.0)) - logLo) / (logHi - logLo); };
        auto y = [&](double db) { return oy + top + (panelH - top - bottom) * (1.0 - (std::clamp(db, minDb, 60.0) - minDb) / (maxDb - minDb)); };
        out << "<text x=\"" << ox + left << "\" y=\"" << oy + top - 14 << "\" font-size=\"12\">" << p.title << "</text>\n";
        for (double db = 20; db <= 60; db += 10) {
            out << "<line x1=\"" << ox + left << "\" x2=\"" << ox + panelW - right << "\" y1=\"" << y(db) << "\" y2=\"" << y(db) << "\" stroke=\"#ddd\"/>\n";
            out << "<text x=\"" << ox + left - 6 << "\" y=\"" << y(db) + 4 << "\" text-anchor=\"end\">" << (db >= 60 ? "exact, >60" : fmt("%.0f", db)) << "</text>\n";
        }
        for (double decade = 1; decade <= 1e5; decade *= 10)
            for (double m : {1.0, 2.0, 5.0}) {
                const double ms = decade * m;
                if (std::log10(ms) < logLo || std::log10(ms) > logHi) continue;
                out << "<line x1=\"" << x(ms) << "\" x2=\"" << x(ms) << "\" y1=\"" << y(60) - 12 << "\" y2=\"" << y(minDb) << "\" stroke=\"#eee\"/>\n";
                out << "<text x=\"" << x(ms) << "\" y=\"" << y(minDb) + 14 << "\" text-anchor=\"middle\">" << fmt("%.0f", ms) << "</text>\n";
            }
        out << "<text x=\"" << ox + (left + panelW - right) / 2 << "\" y=\"" << oy + panelH - 12
            << "\" text-anchor=\"middle\">frame time, render + encode (ms, log scale)</text>\n";
        out << "<text transform=\"translate(" << ox + 14 << "," << y(40) << ") rotate(-90)\" text-anchor=\"middle\">PSNR against the reference (dB)</text>\n";
        for (const Point& pt : p.points) {
            const char* c = colours[knobColour[pt.knob]];
            const std::string fill = pt.hollow ? "fill=\"white\" stroke=\"" + std::string(c) + "\" stroke-width=\"1.5\"" : "fill=\"" + std::string(c) + "\"";
            const std::string tip = "<title>" + pt.knob + " " + pt.label + ": " + fmt("%.1f", pt.ms) + " ms, " + (pt.db >= 60 ? "exact or over 60 dB" : fmt("%.1f dB", pt.db)) +
                                    "</title>";
            if (pt.square)
                out << "<rect x=\"" << x(pt.ms) - 4 << "\" y=\"" << y(pt.db) - 4 << "\" width=\"8\" height=\"8\" " << fill << ">" << tip << "</rect>\n";
            else
                out << "<circle cx=\"" << x(pt.ms) << "\" cy=\"" << y(pt.db) << "\" r=\"4\" " << fill << ">" << tip << "</circle>\n";
            // Labels for what is not exact (the exact ones crowd the top line).
            if (pt.db < 60)
                out << "<text x=\"" << x(pt.ms) + 6 << "\" y=\"" << y(pt.db) - 4 << "\" font-size=\"8\" fill=\"" << c << "\">" << pt.label << "</text>\n";
        }
    }
    // The legend: a colour a knob, then the marks.
    const double lx = columns * panelW + 10;
    int k = 0;
    for (const auto& [knob, colour] : knobColour) {
        const double ly = 60 + 18 * k++;
        out << "<circle cx=\"" << lx + 6 << "\" cy=\"" << ly - 4 << "\" r=\"5\" fill=\"" << colours[colour] << "\"/>\n";
        out << "<text x=\"" << lx + 16 << "\" y=\"" << ly << "\">" << knob << "</text>\n";
    }
    const double ly = 60 + 18 * k + 10;
    out << "<circle cx=\"" << lx + 6 << "\" cy=\"" << ly - 4 << "\" r=\"4\" fill=\"#555\"/><text x=\"" << lx + 16 << "\" y=\"" << ly << "\">near view</text>\n";
    out << "<circle cx=\"" << lx + 6 << "\" cy=\"" << ly + 14 << "\" r=\"4\" fill=\"white\" stroke=\"#555\" stroke-width=\"1.5\"/><text x=\"" << lx + 16 << "\" y=\""
        << ly + 18 << "\">far view</text>\n";
    out << "<rect x=\"" << lx + 2 << "\" y=\"" << ly + 28 << "\" width=\"8\" height=\"8\" fill=\"#555\"/><text x=\"" << lx + 16 << "\" y=\"" << ly + 36
        << "\">drag (median frame)</text>\n";
    out << "</svg>\n";
}

} // namespace glyphcast::tools::knobs
