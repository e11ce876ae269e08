// glyphcast-loadtest: N WebSocket clients that behave like the page against a live server,
// reporting frame rate, latency, bytes and errors. See --help.

#include "protocol/CameraPath.h"
#include "server/tools/CommandLine.h"
#include "server/tools/LoadClient.h"
#include "server/tools/WsUrl.h"

#include <boost/json.hpp>

#include <algorithm>
#include <utility>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace json = boost::json;
using namespace glyphcast;
using glyphcast::tools::CommandLine;
using glyphcast::tools::interpolatedPercentile;
using glyphcast::tools::ClientResult;
using glyphcast::tools::Phase;
using Options = glyphcast::tools::LoadTestOptions;

constexpr const char* kSynopsis = R"(usage: glyphcast-loadtest --url ws://HOST:PORT [options]

Opens N WebSocket clients that act like the browser page (a viewport, a camera update every
animation frame, an acknowledgement for every frame) and reports, per client and in total,
frames per second, the latency from a camera being sent to the frame that shows it (p50, p95,
p99), that latency less the server's render and encode time, bytes per second, camera
updates superseded before they were rendered, and errors. Exits 1 if any client saw an error.)";

constexpr const char* kNotes = R"(With --ramp, a client that gets no frame inside the window is counted apart ("got no frame"):
with many clients the server's frames per second can be fewer than the clients per window.)";

// The options, as --help lists them.
CommandLine commandLine() {
    CommandLine cl("glyphcast-loadtest", kSynopsis, kNotes);
    cl.add()("url", CommandLine::value("URL"), "ws://HOST:PORT[/ws][?token=T] (the URL glyphcast-server prints works, with http:// and without /ws)")
        ("token", CommandLine::value("T"), "the access token (or in the URL)")
        ("clients", CommandLine::value("N"), "clients at once (default 4)")
        ("duration", CommandLine::value("S"), "seconds to measure (default 10), after a one-second warm-up")
        ("path", CommandLine::value("KIND"),
         "orbit (default): each client orbits the data set, 30 degrees a second, from its own starting angle; random: a random walk "
         "around it; or a camera path JSON file (docs/PROTOCOL.md), looped")
        ("size", CommandLine::value("WxH"), "viewport in device pixels (default 1024x1024)")
        ("rate", CommandLine::value("HZ"),
         "camera updates per second (default 60, as requestAnimationFrame); 0: the next camera as soon as a frame arrives (measures pure "
         "latency)")
        ("quality", CommandLine::value("Q"), "interactive JPEG quality to ask for (default: the server's, 80)")
        ("codec", CommandLine::value("NAME"), "the interactive stream to ask for: jpeg (default) or h264 (video; a server without it sends JPEG)")
        ("max-kbps", CommandLine::value("K"), "the stream's budget in kbit/s to ask for (default 0: none)")
        ("step", CommandLine::value("DEG"), "the orbit turns DEG degrees for each camera sent instead of 30 degrees a second (with --rate 0: per frame)")
        ("throttle-kbps", CommandLine::value("K"),
         "each client reads as if through a K kbit/s link: a frame is taken, and acknowledged, when its bytes would have come through")
        ("dataset", CommandLine::value("NAME"), "the data set to view (default: the server's first)")
        ("ramp", CommandLine::flag(),
         "1, 2, 4, ... clients (--duration each) until the median frame rate per client falls below --floor; reports the largest N "
         "that held it")
        ("floor", CommandLine::value("FPS"), "for --ramp (default 10)")
        ("max-clients", CommandLine::value("N"), "for --ramp (default 256)")
        ("play", CommandLine::value("N"),
         "the first N clients play the data set's timesteps, camera held still, each next timestep asked for once the frame of the last "
         "came (looping); the others move their camera. Reports the players' timesteps a second and the viewers' frame intervals apart")
        ("play-rate", CommandLine::value("HZ"), "timesteps a second a player asks for at most (default 0: as fast as frames come)")
        ("json", CommandLine::value("FILE"), "also write the results as JSON");
    return cl;
}


void printPhase(const Phase& p, bool perClient) {
    if (perClient) {
        std::printf("client   fps   latency p50    p95    p99 ms   over render+encode p50   MB/s  superseded  glyphs p50  cells %% p50  errors\n");
        for (std::size_t i = 0; i < p.results.size(); ++i) {
            const ClientResult& r = p.results[i];
            std::printf("%6zu %6.2f   %8.1f %6.1f %6.1f      %8.1f               %6.2f  %10llu  %10.0f  %11.1f  %6llu%s%s\n", i,
                        static_cast<double>(r.frames) / r.seconds, interpolatedPercentile(r.latencyMs, 0.5), interpolatedPercentile(r.latencyMs, 0.95), interpolatedPercentile(r.latencyMs, 0.99),
                        interpolatedPercentile(r.overheadMs, 0.5), static_cast<double>(r.bytes) / r.seconds / 1e6, static_cast<unsigned long long>(r.superseded),
                        interpolatedPercentile(r.glyphsDrawn, 0.5), interpolatedPercentile(r.cellsVisiblePercent, 0.5),
                        static_cast<unsigned long long>(r.errors), r.firstError.empty() ? "" : "  ", r.firstError.c_str());
        }
    }
    std::printf("total  %d client%s: %.2f fps per client (median), %.1f fps in all; latency p50 %.1f, p95 %.1f, p99 %.1f ms "
                "(p50 %.1f ms over render + encode); %.2f MB/s; %llu frames, %llu cameras superseded, %llu errors%s\n",
                p.clients, p.clients == 1 ? "" : "s", p.fpsPerClientMedian, p.fpsTotal, p.latencyP50, p.latencyP95, p.latencyP99, p.overheadP50,
                p.megabytesPerSecond, static_cast<unsigned long long>(p.frames), static_cast<unsigned long long>(p.superseded),
                static_cast<unsigned long long>(p.errors),
                p.starved ? ("; " + std::to_string(p.starved) + " clients got no frame in the window (lengthen --duration)").c_str() : "");
    for (const ClientResult& r : p.results)
        if (!r.renderer.empty()) {
            std::printf("server renderer: %s (engine %s)\n", r.renderer.c_str(), r.engine.empty() ? "?" : r.engine.c_str());
            break;
        }
    std::printf("server a frame: glyphs drawn p50 %.0f, p95 %.0f; cells visible p50 %.1f%%, p95 %.1f%%\n", p.glyphsP50, p.glyphsP95, p.cellsP50, p.cellsP95);
    std::printf("stream: %.0f bytes an interactive frame (mean), render p50 %.2f ms, encode p50 %.2f ms; %llu video frames (%llu key), %llu JPEG; "
                "the server's budget p50 %.0f kbit/s, link p50 %.0f kbit/s (0: none)\n",
                p.bytesPerFrame, p.renderP50, p.encodeP50, static_cast<unsigned long long>(p.videoFrames), static_cast<unsigned long long>(p.keyFrames),
                static_cast<unsigned long long>(p.jpegFrames), p.budgetP50, p.linkP50);
    if (p.players)
        std::printf("players %d: %.2f timesteps/s (median), asked to shown p50 %.1f, p95 %.1f ms; viewers %d: frame interval p50 %.1f, p95 %.1f ms, "
                    "latency p95 %.1f ms\n",
                    p.players, p.playerTimestepsPerSecond, p.playerStepP50, p.playerStepP95, p.viewers, p.viewerIntervalP50, p.viewerIntervalP95,
                    p.viewerLatencyP95);
    else
        std::printf("viewers %d: frame interval p50 %.1f, p95 %.1f ms\n", p.viewers, p.viewerIntervalP50, p.viewerIntervalP95);
    std::fflush(stdout);
}

json::object phaseJson(const Phase& p) {
    json::array clients;
    for (const ClientResult& r : p.results)
        clients.push_back(json::object{{"role", r.player ? "player" : "viewer"},
                                       {"timesteps_per_s", static_cast<double>(r.timestepsShown) / r.seconds},
                                       {"fps", static_cast<double>(r.frames) / r.seconds},
                                       {"frames", r.frames},
                                       {"latency_ms", json::object{{"p50", interpolatedPercentile(r.latencyMs, 0.5)}, {"p95", interpolatedPercentile(r.latencyMs, 0.95)}, {"p99", interpolatedPercentile(r.latencyMs, 0.99)}}},
                                       {"overhead_ms_p50", interpolatedPercentile(r.overheadMs, 0.5)},
                                       {"glyphs_drawn_p50", interpolatedPercentile(r.glyphsDrawn, 0.5)},
                                       {"cells_visible_percent_p50", interpolatedPercentile(r.cellsVisiblePercent, 0.5)},
                                       {"bytes_per_s", static_cast<double>(r.bytes) / r.seconds},
                                       {"superseded", r.superseded},
                                       {"errors", r.errors},
                                       {"first_error", r.firstError}});
    std::string engine;
    for (const ClientResult& r : p.results)
        if (!r.engine.empty()) engine = r.engine;
    return json::object{{"clients", p.clients},
                        {"engine", engine},
                        {"fps_per_client_median", p.fpsPerClientMedian},
                        {"fps_total", p.fpsTotal},
                        {"latency_ms", json::object{{"p50", p.latencyP50}, {"p95", p.latencyP95}, {"p99", p.latencyP99}}},
                        {"overhead_ms_p50", p.overheadP50},
                        {"glyphs_drawn", json::object{{"p50", p.glyphsP50}, {"p95", p.glyphsP95}}},
                        {"cells_visible_percent", json::object{{"p50", p.cellsP50}, {"p95", p.cellsP95}}},
                        {"megabytes_per_s", p.megabytesPerSecond},
                        {"stream", json::object{{"bytes_per_frame", p.bytesPerFrame}, {"render_ms_p50", p.renderP50}, {"encode_ms_p50", p.encodeP50},
                                                {"budget_kbps_p50", p.budgetP50}, {"link_kbps_p50", p.linkP50},
                                                {"video_frames", p.videoFrames}, {"key_frames", p.keyFrames}, {"jpeg_frames", p.jpegFrames}}},
                        {"frames", p.frames},
                        {"superseded", p.superseded},
                        {"errors", p.errors},
                        {"clients_without_frames", p.starved},
                        {"viewers", json::object{{"clients", p.viewers}, {"frame_interval_ms", json::object{{"p50", p.viewerIntervalP50}, {"p95", p.viewerIntervalP95}}},
                                                 {"latency_ms_p95", p.viewerLatencyP95}}},
                        {"players", json::object{{"clients", p.players}, {"timesteps_per_s", p.playerTimestepsPerSecond},
                                                 {"asked_to_shown_ms", json::object{{"p50", p.playerStepP50}, {"p95", p.playerStepP95}}}}},
                        {"per_client", std::move(clients)}};
}

// The options, checked; a camera path file read and parsed.
Options readOptions(const CommandLine& cl) {
    Options o;
    const std::optional<std::string> url = cl.get("url");
    if (!url) cl.fail("--url is required");
    o.url = *url;
    std::string error;
    const std::optional<tools::WsUrl> parts = tools::parseWsUrl(o.url, error);
    if (!parts) cl.fail(error);
    o.host = parts->host;
    o.port = parts->port;
    o.target = parts->target;
    o.token = parts->token;
    if (auto token = cl.get("token"); token && !token->empty()) o.token = *token;  // over the URL's
    o.clients = static_cast<int>(cl.number("clients", 1, 4096, o.clients));
    o.duration = cl.number("duration", 0.5, 86400, o.duration);
    o.path = cl.get("path", o.path);
    cl.size("size", 8192, o.width, o.height);
    o.rate = cl.number("rate", 0, 1000, o.rate);
    o.quality = static_cast<int>(cl.number("quality", 1, 100, o.quality));
    o.codec = cl.get("codec", o.codec);
    if (o.codec != "jpeg" && o.codec != "h264") cl.fail("--codec must be jpeg or h264, got " + o.codec);
    o.maxKbps = static_cast<int>(cl.number("max-kbps", 0, 1000000, 0));
    o.degreesPerFrame = cl.number("step", 0, 360, 0);
    o.throttleKbps = cl.number("throttle-kbps", 0, 1e7, 0);
    o.dataset = cl.get("dataset", o.dataset);
    o.ramp = cl.has("ramp");
    o.floor = cl.number("floor", 0.01, 1000, o.floor);
    o.maxClients = static_cast<int>(cl.number("max-clients", 1, 4096, o.maxClients));
    o.jsonFile = cl.get("json", o.jsonFile);
    o.players = static_cast<int>(cl.number("play", 0, 4096, 0));
    o.playRate = cl.number("play-rate", 0, 1000, 0);
    if (o.players > o.clients) cl.fail("--play cannot exceed --clients");
    if (o.path != "orbit" && o.path != "random") {
        std::ifstream in(o.path);
        if (!in) cl.fail("--path must be orbit, random or a readable path file, got " + o.path);
        std::stringstream text;
        text << in.rdbuf();
        auto parsed = protocol::parseCameraPath(text.str());
        if (auto* e = std::get_if<std::string>(&parsed)) cl.fail("--path " + o.path + ": " + *e);
        o.pathFile = std::get<protocol::CameraPath>(parsed);
    }
    return o;
}

} // namespace

int main(int argc, char** argv) {
    CommandLine cl = commandLine();
    cl.parse(argc, argv);
    Options o = readOptions(cl);
    const std::string& url = o.url;
    std::printf("glyphcast-loadtest: %s:%s%s, %dx%d, camera %s at %s, %.0f s each (after %.0f s warm-up)\n", o.host.c_str(), o.port.c_str(),
                o.target.c_str(), o.width, o.height, o.path.c_str(), o.rate > 0 ? (std::to_string(static_cast<int>(o.rate)) + " Hz").c_str() : "each frame",
                o.duration, o.warmup);
    json::object out{{"url", url}, {"size", json::array{o.width, o.height}}, {"path", o.path}, {"rate_hz", o.rate}, {"duration_s", o.duration},
                     {"codec", o.codec}, {"max_kbps", o.maxKbps}, {"step_degrees", o.degreesPerFrame}, {"throttle_kbps", o.throttleKbps}};
    std::uint64_t errors = 0;
    if (!o.ramp) {
        const Phase p = runPhase(o, o.clients);
        printPhase(p, true);
        errors = p.errors;
        out["result"] = phaseJson(p);
    } else {
        json::array phases;
        int held = 0;
        for (int n = 1; n <= o.maxClients; n *= 2) {
            const Phase p = runPhase(o, n);
            printPhase(p, false);
            errors += p.errors;
            phases.push_back(phaseJson(p));
            if (p.errors > 0 || p.fpsPerClientMedian < o.floor) break;
            held = n;
        }
        std::printf("ramp   the largest client count that held %.1f fps per client: %d\n", o.floor, held);
        out["ramp"] = std::move(phases);
        out["floor_fps"] = o.floor;
        out["largest_held"] = held;
    }
    if (!o.jsonFile.empty()) {
        std::ofstream f(o.jsonFile);
        f << json::serialize(out) << '\n';
        if (!f) {
            std::fprintf(stderr, "glyphcast-loadtest: cannot write %s\n", o.jsonFile.c_str());
            return 1;
        }
    }
    return errors ? 1 : 0;
}
