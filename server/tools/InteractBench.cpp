// glyphcast-bench interact: what a viewer's interactions cost beside a frame, in one run, through
// the render service (in process, without the network: a pick's answer and a frame's header are
// both a few hundred bytes on the wire, so the socket adds the same to each). One session at
// --size, its camera nudged (a quarter degree of orbit) and its frame awaited; then a pick at
// the middle of the view and its answer awaited; then the highlight of what it picked and that
// frame awaited. Repeated --runs times; medians and the ratios to the frame are printed.

#include "server/tools/Bench.h"
#include "server/tools/CommandLine.h"
#include "server/tools/Median.h"

#include "protocol/Messages.h"
#include "server/service/RenderService.h"

#include <boost/json.hpp>
#include <glm/trigonometric.hpp>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

namespace glyphcast::tools {
namespace {

namespace json = boost::json;
using Clock = std::chrono::steady_clock;

constexpr const char* kSynopsis = R"(usage: glyphcast-bench interact [options]

A viewer's interactions against its frames, through the render service in one process: a
camera nudge (a quarter degree of orbit) to its frame, the same camera again to its frame (a
view held still), a slab clip cut open to its frame and held, a pick to its answer, the picked particle's highlight to its frame, a colour
map change to its frame, a change between two columns held to its frame; --runs times each,
interleaved; medians, and each over the two frames'.
Frames are interactive JPEG at full resolution (the still delay is off), as the pick renders.)";

// The session's text and frames, with the time each came.
class Inbox {
public:
    void text(std::string message) {
        {
            std::lock_guard lock(mutex_);
            texts_.emplace_back(json::parse(message).as_object());
        }
        cv_.notify_all();
    }
    // Waits for a message of `type`; others are dropped. Times out after `limit`.
    json::object next(const std::string& type, std::chrono::seconds limit = std::chrono::seconds(600)) {
        std::unique_lock lock(mutex_);
        const auto until = Clock::now() + limit;
        for (;;) {
            while (!texts_.empty()) {
                json::object o = std::move(texts_.front());
                texts_.pop_front();
                if (o.at("type").as_string() == "error") throw std::runtime_error("server error: " + std::string(o.at("message").as_string()));
                if (o.at("type").as_string() == type) return o;
            }
            if (cv_.wait_until(lock, until) == std::cv_status::timeout) throw std::runtime_error("no " + type + " message in time");
        }
    }

private:
    std::mutex mutex_;
    std::condition_variable cv_;
    std::deque<json::object> texts_;
};

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

} // namespace

int interact(const std::vector<std::string>& args) {
    CommandLine cl("glyphcast-bench interact", kSynopsis);
    cl.add()("data", CommandLine::value("SPEC"), "the data set (default synthetic:crack?n=1000000)")
        ("size", CommandLine::value("WxH"), "the view (default 1024x768)")
        ("runs", CommandLine::value("R"), "rounds of nudge, pick, highlight (default 5)")
        ("positions", CommandLine::value("float|16bit"), "position storage (default float)")
        ("egl-device", CommandLine::value("N"), "EGL device index");
    cl.parse(args);
    int width = 1024, height = 768;
    if (cl.has("size")) cl.size("size", 8192, width, height);
    const int runs = static_cast<int>(cl.integer("runs", 1, 1000, 5));
    service::ServiceConfig config;
    config.datasets = {{"data", cl.get("data", "synthetic:crack?n=1000000")}};
    config.eglDevice = static_cast<int>(cl.integer("egl-device", 0, 64, -1));
    config.stillDelay = std::chrono::hours(1);
    config.limits.maxWidth = config.limits.maxHeight = 8192;
    config.positions = cl.choice("positions", data::parsePositionStorage, data::PositionStorage::Float, "--positions must be float or 16bit");
    const auto loadStart = Clock::now();
    service::RenderService service(config);
    const protocol::DatasetInfo info = service.datasets()[0];
    std::printf("glyphcast-bench interact: %s, %llu particles (loaded in %.1f s), %dx%d, %d runs\n", service.rendererName().c_str(),
                static_cast<unsigned long long>(info.particles), msSince(loadStart) / 1000, width, height, runs);

    auto inbox = std::make_shared<Inbox>();
    const std::uint64_t session = *service.openSession([](std::shared_ptr<const std::string>) {}, [inbox](std::string t) { inbox->text(std::move(t)); });
    auto apply = [&](const protocol::ClientMessage& m) {
        if (auto e = service.apply(session, m)) throw std::runtime_error("refused: " + e->message);
    };
    auto ack = [&](const json::object& stats) { apply(protocol::Ack{static_cast<std::uint64_t>(stats.at("frame").to_number<double>())}); };
    const protocol::Camera start = protocol::namedView(protocol::ViewName::Iso, info.bounds, static_cast<double>(width) / height);
    std::uint64_t seq = 0;
    auto show = [&](const protocol::Camera& c) { apply(protocol::CameraUpdate{c, ++seq}); };
    apply(protocol::Viewport{width, height, 1.0});
    show(start);
    ack(inbox->next("stats"));  // the first frame: shaders compiled, the view's owners found

    // Coloured by a column from here on (the first read of each column, timed apart).
    const bool coloured = info.colourBy.size() >= 1;
    std::vector<std::string> columns(info.colourBy.begin(), info.colourBy.begin() + static_cast<long>(std::min<std::size_t>(2, info.colourBy.size())));
    auto colourFrame = [&](const protocol::Settings& change, const std::string& column, const char* map) {
        const auto t0 = Clock::now();
        apply(change);
        for (;;) {
            const json::object st = inbox->next("stats");
            ack(st);
            const json::value& c = st.at("colour");
            if (c.is_object() && c.at("column").as_string() == column && c.at("map").as_string() == map) return msSince(t0);
        }
    };
    std::vector<double> firstReads;
    for (const std::string& column : columns) {
        protocol::Settings s;
        s.colourBy = column;
        firstReads.push_back(colourFrame(s, column, "viridis"));
    }
    if (!columns.empty()) {
        protocol::Settings s;
        s.colourBy = columns[0];
        colourFrame(s, columns[0], "viridis");
    }

    std::vector<double> frameMs, renderMs, stillMs, pickMs, highlightMs, mapMs, columnMs, clipMs, clipStillMs;
    std::size_t hits = 0;
    std::uint64_t clipped = 0;
    for (int r = 0; r < runs; ++r) {
        auto t0 = Clock::now();
        const protocol::Camera c = protocol::orbit(start, glm::radians(0.25 * (r + 1)), 0.0);
        show(c);
        const json::object frame = inbox->next("stats");
        frameMs.push_back(msSince(t0));
        renderMs.push_back(frame.at("renderMs").to_number<double>());
        ack(frame);
        t0 = Clock::now();
        show(c);  // the same camera again: what a frame of a view held still costs
        ack(inbox->next("stats"));
        stillMs.push_back(msSince(t0));

        // A slab a tenth of the set wide through its middle, cut open: its first frame, the
        // same view held (the clip's cells are never read), and the clip cleared again.
        protocol::Settings slab;
        slab.clip = protocol::Clip{};
        const double mid = 0.5 * (info.bounds.lo.x + info.bounds.hi.x), half = 0.05 * (info.bounds.hi.x - info.bounds.lo.x);
        slab.clip->slab = protocol::ClipSlab{0, mid - half, mid + half};
        slab.clip->cap = true;
        t0 = Clock::now();
        apply(slab);
        for (;;) {
            const json::object st = inbox->next("stats");
            ack(st);
            if (st.at("clipped").to_number<double>() > 0) {
                clipped = static_cast<std::uint64_t>(st.at("clipped").to_number<double>());
                break;
            }
        }
        clipMs.push_back(msSince(t0));
        t0 = Clock::now();
        show(c);
        ack(inbox->next("stats"));
        clipStillMs.push_back(msSince(t0));
        protocol::Settings whole;
        whole.clip = protocol::Clip{};
        apply(whole);
        for (;;) {
            const json::object st = inbox->next("stats");
            ack(st);
            if (st.at("clipped").to_number<double>() == 0) break;
        }
        show(c);  // a held frame of the whole set again, for the next round's pick
        ack(inbox->next("stats"));

        t0 = Clock::now();
        apply(protocol::Pick{0.5, 0.5, static_cast<std::uint64_t>(r + 1)});
        const json::object pick = inbox->next("pick");
        pickMs.push_back(msSince(t0));
        if (!pick.at("hit").as_bool()) continue;
        ++hits;
        protocol::Settings highlight;
        highlight.highlight = std::vector<std::uint32_t>{static_cast<std::uint32_t>(pick.at("id").to_number<double>())};
        t0 = Clock::now();
        apply(highlight);
        const json::object lit = inbox->next("stats");
        highlightMs.push_back(msSince(t0));
        ack(lit);
        protocol::Settings clear;
        clear.highlight = std::vector<std::uint32_t>{};
        apply(clear);
        ack(inbox->next("stats"));
        if (!coloured) continue;
        // A map change and back, then (with two columns) another column and back.
        protocol::Settings map;
        map.colourMap = protocol::ColourMap::Coolwarm;
        mapMs.push_back(colourFrame(map, columns[0], "coolwarm"));
        map.colourMap = protocol::ColourMap::Viridis;
        mapMs.push_back(colourFrame(map, columns[0], "viridis"));
        if (columns.size() < 2) continue;
        protocol::Settings column;
        column.colourBy = columns[1];
        columnMs.push_back(colourFrame(column, columns[1], "viridis"));
        column.colourBy = columns[0];
        columnMs.push_back(colourFrame(column, columns[0], "viridis"));
    }
    service.closeSession(session);
    const double frame = median(frameMs), still = median(stillMs);
    auto frames = [&](double ms) { return std::make_pair(frame > 0 ? ms / frame : 0.0, still > 0 ? ms / still : 0.0); };
    std::printf("frame, camera moved (nudged to its frame): %.1f ms (render %.1f ms)\n", frame, median(renderMs));
    std::printf("frame, camera held (the same camera again): %.1f ms\n", still);
    std::printf("slab clip, cut open (a tenth of x through the middle; %llu particles clipped): first frame %.1f ms (%.2f held frames), held %.1f ms "
                "(%.2f of the whole set's)\n",
                static_cast<unsigned long long>(clipped), median(clipMs), median(clipMs) / still, median(clipStillMs), median(clipStillMs) / still);
    const auto [pickMoving, pickStill] = frames(median(pickMs));
    std::printf("pick (sent to answered): %.1f ms: %.2f moving frames, %.2f held frames; %zu of %d hit\n", median(pickMs), pickMoving, pickStill, hits, runs);
    if (!highlightMs.empty()) {
        const auto [litMoving, litStill] = frames(median(highlightMs));
        std::printf("highlight (setting to its frame): %.1f ms: %.2f moving frames, %.2f held frames\n", median(highlightMs), litMoving, litStill);
    }
    for (std::size_t k = 0; k < firstReads.size(); ++k)
        std::printf("first colouring by %s (the column read, gathered, uploaded; to its frame): %.1f ms\n", columns[k].c_str(), firstReads[k]);
    if (!mapMs.empty()) {
        const auto [mapMoving, mapStill] = frames(median(mapMs));
        std::printf("colour map change (setting to its frame): %.1f ms: %.2f moving frames, %.2f held frames\n", median(mapMs), mapMoving, mapStill);
    }
    if (!columnMs.empty()) {
        const auto [colMoving, colStill] = frames(median(columnMs));
        std::printf("column change, both held (setting to its frame): %.1f ms: %.2f moving frames, %.2f held frames\n", median(columnMs), colMoving, colStill);
    }
    return 0;
}

} // namespace glyphcast::tools
