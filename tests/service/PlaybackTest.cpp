// Trajectories through the render service, without the network, on llvmpipe: a viewer whose
// timestep loads keeps seeing the last one and nobody else waits; a playing viewer's next
// timesteps load before it asks; a file that grows tells every viewer; a timestep lost to a
// cut file is an error for the viewer who asked, who keeps the picture it had.

#include "protocol/Messages.h"
#include "server/service/RenderService.h"

#include "tests/support/ServiceViewer.h"
#include "tests/support/TestSupport.h"

#include <boost/json.hpp>
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>

namespace glyphcast {
namespace {

using namespace std::chrono_literals;
namespace json = boost::json;

// `atoms` atoms on a line in x, all moved +step/100 in y.
std::string timestep(int step, int atoms = 400) {
    std::string text = "ITEM: TIMESTEP\n" + std::to_string(step) + "\nITEM: NUMBER OF ATOMS\n" + std::to_string(atoms) +
                       "\nITEM: BOX BOUNDS pp pp pp\n0 40\n0 40\n0 40\n";
    text += "ITEM: ATOMS id type x y z\n";
    for (int a = 0; a < atoms; ++a)
        text += std::to_string(a + 1) + " 1 " + std::to_string(0.1 * a) + " " + std::to_string(10 + step / 100) + " 20\n";
    return text;
}

// Holds loads of the timesteps it is told to until released.
class LoadGate {
public:
    void hold(std::uint64_t timestep) {
        std::lock_guard lock(mutex_);
        held_.insert(timestep);
    }
    void release() {
        {
            std::lock_guard lock(mutex_);
            held_.clear();
        }
        cv_.notify_all();
    }
    void operator()(const service::FrameKey& key) {
        std::unique_lock lock(mutex_);
        started_.push_back(key.timestep);
        cv_.wait(lock, [&] { return !held_.count(key.timestep); });
    }
    std::vector<std::uint64_t> started() const {
        std::lock_guard lock(mutex_);
        return started_;
    }

private:
    mutable std::mutex mutex_;
    std::condition_variable cv_;
    std::set<std::uint64_t> held_;
    std::vector<std::uint64_t> started_;
};

using test::Viewer;

protocol::Settings timestepSettings(std::uint64_t t) {
    protocol::Settings s;
    s.timestep = t;
    return s;
}

std::uint64_t shownTimestep(const json::object& stats) { return static_cast<std::uint64_t>(stats.at("timestep").to_number<double>()); }

class Playback : public ::testing::Test {
protected:
    void start(const std::string& text, std::chrono::milliseconds poll = 0ms) {
        path = dir.write("run.dump", text);
        service::ServiceConfig config;
        config.datasets = {{"run", path}};
        config.stillDelay = 10000ms;  // no stills unless a test asks
        config.poll = poll;
        config.beforeLoad = [this](const service::FrameKey& key) { gate(key); };
        service = std::make_unique<service::RenderService>(config);
    }
    void TearDown() override {
        gate.release();
        if (service) service->stop();
    }
    test::TempDir dir;
    std::string path;
    LoadGate gate;
    std::unique_ptr<service::RenderService> service;
};

TEST_F(Playback, AViewerWhoseTimestepLoadsKeepsItsPictureAndNobodyWaitsForIt) {
    start(timestep(0) + timestep(100) + timestep(200));
    Viewer a(*service), b(*service);
    a.start();
    b.start();
    const auto first = a.next("stats");
    ASSERT_TRUE(first);
    EXPECT_EQ(shownTimestep(*first), 0u);
    EXPECT_EQ(first->at("dataset").as_string(), "run");
    ASSERT_TRUE(b.next("stats"));

    gate.hold(2);
    a.apply(timestepSettings(2));
    const auto loading = a.next("timestep");
    ASSERT_TRUE(loading) << "the page is told its timestep is loading";
    EXPECT_EQ(loading->at("state").as_string(), "loading");
    EXPECT_EQ(static_cast<std::uint64_t>(loading->at("timestep").to_number<double>()), 2u);
    // A camera move while it loads: a frame of the timestep it had.
    a.look(0.3);
    const auto stale = a.next("stats");
    ASSERT_TRUE(stale);
    EXPECT_EQ(shownTimestep(*stale), 0u);
    // The other viewer's frames keep coming while the load is held.
    for (int k = 1; k <= 5; ++k) {
        b.look(0.1 * k);
        const auto s = b.next("stats", 5s);
        ASSERT_TRUE(s) << "viewer b waited for a's load at frame " << k;
        EXPECT_EQ(shownTimestep(*s), 0u);
    }
    // Released: a gets its timestep without asking again.
    gate.release();
    const auto landed = a.next("stats");
    ASSERT_TRUE(landed);
    EXPECT_EQ(shownTimestep(*landed), 2u);
}

TEST_F(Playback, APlayingViewersNextTimestepsLoadBeforeItAsksInItsDirection) {
    std::string text;
    for (int s = 0; s < 12; ++s) text += timestep(s * 100, 50);
    start(text);
    Viewer a(*service);
    a.start();
    ASSERT_TRUE(a.next("stats"));
    protocol::Settings play;
    play.timestep = 3;
    play.playing = true;
    play.playDirection = -1;
    play.loop = true;
    a.apply(play);
    const auto shown = a.next("stats");
    ASSERT_TRUE(shown);
    EXPECT_EQ(shownTimestep(*shown), 3u);
    // Backwards from 3, wrapping: 2, 1, 0 (held since start), 11.
    const auto until = std::chrono::steady_clock::now() + 10s;
    auto has = [&](std::uint64_t t) {
        const auto s = gate.started();
        return std::find(s.begin(), s.end(), t) != s.end();
    };
    while (!(has(2) && has(1) && has(11)) && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(5ms);
    EXPECT_TRUE(has(2) && has(1) && has(11)) << "prefetched in the playing direction, around the end";
    EXPECT_FALSE(has(4)) << "nothing ahead in the other direction";
    // Stepping on to 2 shows it without a loading message: it was there already.
    a.apply(timestepSettings(2));
    const auto next = a.next("stats");
    ASSERT_TRUE(next);
    EXPECT_EQ(shownTimestep(*next), 2u);
}

TEST_F(Playback, AGrowingFileTellsEveryViewerAndALostTimestepIsAnErrorForWhoAsked) {
    start(timestep(0) + timestep(100), 20ms);
    Viewer a(*service), b(*service);
    a.start();
    b.start();
    ASSERT_TRUE(a.next("stats"));
    ASSERT_TRUE(b.next("stats"));
    EXPECT_TRUE(service->datasets()[0].following);
    {
        std::ofstream out(path, std::ios::app);
        out << timestep(200);
    }
    for (Viewer* v : {&a, &b}) {
        const auto update = v->next("datasets");
        ASSERT_TRUE(update) << "every viewer hears of the new timestep";
        const json::object& d = update->at("datasets").as_array()[0].as_object();
        EXPECT_EQ(d.at("timesteps").to_number<double>(), 3.0);
        EXPECT_EQ(d.at("steps").as_array().back().to_number<double>(), 200.0);
    }
    a.apply(timestepSettings(2));
    const auto grown = a.next("stats");
    ASSERT_TRUE(grown);
    EXPECT_EQ(shownTimestep(*grown), 2u);

    // Cut below timestep 1: asking for it is an error for a; a keeps its picture, and b is served.
    std::filesystem::resize_file(path, timestep(0).size() + 10);
    const auto broken = a.next("datasets");
    ASSERT_TRUE(broken);
    EXPECT_NE(std::string(broken->at("datasets").as_array()[0].as_object().at("error").as_string()).find("cut or rewritten"), std::string::npos);
    a.apply(timestepSettings(1));
    std::optional<json::object> failed = a.next("timestep");  // loading, then failed
    if (failed && failed->at("state").as_string() == "loading") failed = a.next("timestep");
    ASSERT_TRUE(failed);
    EXPECT_EQ(failed->at("state").as_string(), "failed");
    EXPECT_NE(std::string(failed->at("message").as_string()).find("cut or rewritten"), std::string::npos) << json::serialize(*failed);
    a.look(0.5);
    const auto kept = a.next("stats");
    ASSERT_TRUE(kept);
    EXPECT_EQ(shownTimestep(*kept), 2u) << "the picture it had, from memory";
    b.look(0.5);
    ASSERT_TRUE(b.next("stats"));
}

} // namespace
} // namespace glyphcast
