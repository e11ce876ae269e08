// The timestep cache on llvmpipe: loads on its own threads, once each, evicted past the budget
// but never what is wanted or shown; prefetching within the budget; refusals; files that grow,
// one file or a file a timestep, and files cut while served.

#include "renderer/gl/EglContext.h"
#include "renderer/gl/ScalarColumn.h"
#include "renderer/gl/Scene.h"
#include "server/service/TimestepCache.h"

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

namespace glyphcast {
namespace {

using namespace std::chrono_literals;
using service::FrameKey;
using service::TimestepCache;

// One timestep of four atoms, moved +step/100 in x, with a per-atom column.
std::string timestep(int step) {
    std::string text = "ITEM: TIMESTEP\n" + std::to_string(step) + "\nITEM: NUMBER OF ATOMS\n4\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n0 10\n";
    text += "ITEM: ATOMS id type x y z c_pe\n";
    for (int a = 0; a < 4; ++a) text += std::to_string(a + 1) + " 1 " + std::to_string(1 + a + step / 100) + " 2 3 " + std::to_string(-3.0 - a) + "\n";
    return text;
}

std::string threeSteps() { return timestep(0) + timestep(100) + timestep(200); }

void append(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary | std::ios::app);
    out << text;
}

// acquire() until the load lands (10 s at most).
TimestepCache::Lookup settle(TimestepCache& cache, const FrameKey& key) {
    const auto until = std::chrono::steady_clock::now() + 10s;
    for (;;) {
        TimestepCache::Lookup found = cache.acquire(key);
        if (found.state != TimestepCache::State::Loading || std::chrono::steady_clock::now() > until) return found;
        std::this_thread::sleep_for(1ms);
    }
}

// Waits until the cache has no load queued or under way.
void drain(TimestepCache& cache) {
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < until) {
        const TimestepCache::Stats s = cache.stats();
        if (s.queued == 0 && s.loading == 0) return;
        std::this_thread::sleep_for(1ms);
    }
    ADD_FAILURE() << "loads did not finish";
}

double minX(const gl::Scene& scene) {
    double x = 1e9;
    scene.particles().forEachPosition([&](std::size_t, glm::vec3 p) { x = std::min(x, scene.origin().x + p.x); });
    return x;
}

class TimestepCacheGL : public ::testing::Test {
protected:
    static void SetUpTestSuite() { context = std::make_unique<gl::EglContext>(); }
    static void TearDownTestSuite() { context.reset(); }
    static inline std::unique_ptr<gl::EglContext> context;
    test::TempDir dir;
};

TEST_F(TimestepCacheGL, LoadsOffTheCallingThreadOnceAndEvictsOnlyWhatNobodyWantsOrShows) {
    const std::string run = dir.write("run.dump", threeSteps());
    std::uint64_t firstBytes = 0, stepBytes = 0;
    {
        TimestepCache roomy({{"run", run}, {"crack", "synthetic:crack?n=2000"}}, {});
        firstBytes = roomy.stats().bytes;
        const auto before = roomy.stats().bytes;
        ASSERT_NE(settle(roomy, {0, 1, ""}).scene, nullptr);
        stepBytes = roomy.stats().bytes - before;
        roomy.clear();
    }
    ASSERT_GT(stepBytes, 0u);
    service::TimestepCacheConfig config;
    config.budgetBytes = firstBytes + stepBytes + stepBytes / 2;  // the first timesteps and one more
    TimestepCache cache({{"run", run}, {"crack", "synthetic:crack?n=2000"}}, config);
    ASSERT_EQ(cache.infos().size(), 2u);
    EXPECT_EQ(cache.infos()[0].timesteps, 3u);
    EXPECT_EQ(cache.infos()[0].steps, (std::vector<std::uint64_t>{0, 100, 200})) << "the dump's own step numbers";
    EXPECT_EQ(cache.infos()[0].particles, 4u);
    EXPECT_TRUE(cache.infos()[0].following) << "a file can grow";
    EXPECT_FALSE(cache.infos()[1].following) << "a synthetic set cannot";
    EXPECT_EQ(cache.infos()[1].particles, 2000u);
    EXPECT_EQ(cache.stats().budgetBytes, config.budgetBytes);

    // The first timesteps are there at once; another is queued, not loaded by the caller.
    EXPECT_EQ(cache.acquire({1, 0, ""}).state, TimestepCache::State::Ready);
    const std::shared_ptr<gl::Scene> run0 = cache.acquire({0, 0, ""}).scene;
    ASSERT_NE(run0, nullptr);
    EXPECT_EQ(cache.acquire({0, 2, ""}).state, TimestepCache::State::Loading);
    TimestepCache::Lookup run2 = settle(cache, {0, 2, ""});
    ASSERT_EQ(run2.state, TimestepCache::State::Ready) << run2.error;
    EXPECT_NEAR(minX(*run2.scene), 3.0, 1e-5) << "timestep 2 moved +2 in x";
    EXPECT_EQ(cache.acquire({0, 2, ""}).scene, run2.scene) << "held: not loaded again";
    EXPECT_EQ(cache.stats().loads, 1u);

    // Timestep 1 needs room: not run2 (shown: held here) nor run0 (held too); crack, which
    // nobody holds or wants, goes.
    cache.want({{0, 1, ""}}, {});
    ASSERT_EQ(settle(cache, {0, 1, ""}).state, TimestepCache::State::Ready);
    EXPECT_GE(cache.stats().evictions, 1u);
    EXPECT_EQ(cache.acquire({0, 2, ""}).scene, run2.scene) << "a scene somebody shows stays";
    EXPECT_EQ(cache.acquire({0, 0, ""}).scene, run0);
    EXPECT_EQ(cache.acquire({1, 0, ""}).state, TimestepCache::State::Loading) << "crack was evicted: loaded again";
    drain(cache);

    // A colouring is a column of the timestep's scene: the same scene, the column read apart and
    // gathered into its order (atom id k has c_pe -2 - k).
    const std::uint64_t loads = cache.stats().loads;
    const TimestepCache::Lookup coloured = settle(cache, {0, 0, "c_pe"});
    ASSERT_EQ(coloured.state, TimestepCache::State::Ready) << coloured.error;
    EXPECT_EQ(coloured.scene, run0) << "the positions are not read again";
    ASSERT_NE(coloured.column, nullptr);
    EXPECT_EQ(cache.stats().loads, loads + 1) << "the column's load";
    EXPECT_EQ(coloured.column->name(), "c_pe");
    EXPECT_EQ(coloured.column->range(), glm::vec2(-6.0f, -3.0f));
    ASSERT_EQ(coloured.column->count(), 4u);
    for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(coloured.column->valueAt(i), -2.0f - static_cast<float>(run0->keys()->keyOf[i])) << i;
    EXPECT_FALSE(run0->particles().attribute.has_value()) << "scenes hold no column";
    EXPECT_EQ(cache.columnsOf(0, 0, *run0).size(), 1u) << "what a pick reports";
    EXPECT_TRUE(cache.settled({0, 0, "c_pe"}));
    EXPECT_FALSE(cache.settled({0, 1, "c_pe"})) << "timestep 1's column is not read";

    // What the data set does not hold fails at once, naming it.
    const TimestepCache::Lookup past = cache.acquire({0, 3, ""});
    EXPECT_EQ(past.state, TimestepCache::State::Failed);
    EXPECT_NE(past.error.find("timestep 3 of \"run\", which has 3"), std::string::npos) << past.error;
    EXPECT_EQ(cache.acquire({0, 0, "vx"}).state, TimestepCache::State::Failed);
    cache.clear();
}

TEST_F(TimestepCacheGL, ATimestepWantedColouredReadsItsColumnInTheSameParse) {
    TimestepCache cache({{"run", dir.write("run.dump", threeSteps())}}, {});
    cache.want({{0, 2, "c_pe"}}, {});  // what a playing viewer's next timestep asks for
    drain(cache);
    EXPECT_EQ(cache.stats().loads, 1u) << "one read of the file gave the scene and its column";
    const TimestepCache::Lookup found = cache.acquire({0, 2, "c_pe"});
    ASSERT_EQ(found.state, TimestepCache::State::Ready) << found.error;
    ASSERT_NE(found.column, nullptr);
    EXPECT_EQ(found.column->order(), found.scene->keys()) << "sorted with the particles";
    for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(found.column->valueAt(i), -2.0f - static_cast<float>(found.scene->keys()->keyOf[i]));
    EXPECT_EQ(cache.acquire({0, 2, ""}).scene, found.scene);
    cache.clear();
}

TEST_F(TimestepCacheGL, PrefetchesInOrderWhileTheBudgetAllowsAndDropsWhatIsNoLongerWanted) {
    std::string text;
    for (int s = 0; s < 10; ++s) text += timestep(s * 100);
    const std::string run = dir.write("ten.dump", text);
    std::uint64_t firstBytes = 0, stepBytes = 0;
    {
        TimestepCache roomy({{"run", run}}, {});
        firstBytes = roomy.stats().bytes;
        ASSERT_NE(settle(roomy, {0, 1, ""}).scene, nullptr);
        stepBytes = roomy.stats().bytes - firstBytes;
        roomy.clear();
    }
    service::TimestepCacheConfig config;
    config.budgetBytes = firstBytes + 3 * stepBytes + stepBytes / 2;  // the first and three more
    config.loaders = 1;
    TimestepCache cache({{"run", run}}, config);
    // Playing from 0: the next nine are wanted, three fit.
    std::vector<FrameKey> next;
    for (std::uint64_t t = 1; t < 10; ++t) next.push_back({0, t, ""});
    cache.want({{0, 0, ""}}, next);
    drain(cache);
    EXPECT_EQ(cache.stats().loads, 3u);
    EXPECT_TRUE(cache.settled({0, 1, ""}));
    EXPECT_TRUE(cache.settled({0, 3, ""}));
    EXPECT_FALSE(cache.settled({0, 4, ""})) << "past the budget";
    // The player moved on to 2: 1 and 0 are behind it and make room for 4 and 5.
    cache.want({{0, 2, ""}}, {{0, 3, ""}, {0, 4, ""}, {0, 5, ""}});
    drain(cache);
    EXPECT_TRUE(cache.settled({0, 4, ""}));
    EXPECT_TRUE(cache.settled({0, 5, ""}));
    EXPECT_FALSE(cache.settled({0, 0, ""})) << "evicted: behind the player";
    EXPECT_LE(cache.stats().bytes, config.budgetBytes);
    // Stopped: nothing more is fetched.
    const std::uint64_t loads = cache.stats().loads;
    cache.want({{0, 2, ""}}, {});
    drain(cache);
    EXPECT_EQ(cache.stats().loads, loads);
    // What is shown loads even past the budget.
    cache.want({{0, 2, ""}, {0, 7, ""}, {0, 8, ""}, {0, 9, ""}}, {});
    drain(cache);
    EXPECT_TRUE(cache.settled({0, 9, ""}));
    cache.clear();
}

// A trajectory played forward: each timestep after the first is gathered into the order of
// the one held beside it and keeps its grid (boxes recomputed), and shows its own positions;
// with keepLayouts off, every timestep is sorted afresh.
TEST_F(TimestepCacheGL, PlayingForwardKeepsTheLastTimestepsLayoutAndShowsEachTimestepsOwnAtoms) {
    constexpr int kAtoms = 3000, kSteps = 5;
    auto where = [](int id, int step) { return glm::dvec3(id % 15, id / 15 % 15, id / 225) * 1.1 + glm::dvec3(0.01 * step * ((id % 7) - 3), 0.0, 0.002 * step); };
    std::string text;
    for (int step = 0; step < kSteps; ++step) {
        text += "ITEM: TIMESTEP\n" + std::to_string(step) + "\nITEM: NUMBER OF ATOMS\n" + std::to_string(kAtoms) + "\nITEM: BOX BOUNDS pp pp pp\n0 20\n0 20\n0 20\n";
        text += "ITEM: ATOMS id type x y z\n";
        for (int row = 0; row < kAtoms; ++row) {
            const int id = (row * 7 + step * 31) % kAtoms + 1;  // another order each timestep
            const glm::dvec3 p = where(id, step);
            char line[96];
            std::snprintf(line, sizeof line, "%d %d %.4f %.4f %.4f\n", id, 1 + id % 2, p.x, p.y, p.z);
            text += line;
        }
    }
    const std::string run = dir.write("moving.dump", text);
    for (const bool keep : {true, false}) {
        SCOPED_TRACE(keep ? "layouts kept" : "sorted afresh");
        service::TimestepCacheConfig config;
        config.keepLayouts = keep;
        config.loaders = 1;
        TimestepCache cache({{"run", run}}, config);
        for (std::uint64_t t = 1; t < kSteps; ++t) {
            const TimestepCache::Lookup found = settle(cache, {0, t, ""});
            ASSERT_EQ(found.state, TimestepCache::State::Ready) << found.error;
            const gl::Scene& scene = *found.scene;
            ASSERT_NE(scene.keys(), nullptr);
            ASSERT_EQ(scene.particles().size(), std::size_t{kAtoms});
            std::map<std::uint32_t, std::uint32_t> typeOfParity;  // ids of one parity share a type
            scene.particles().forEachPosition([&](std::size_t i, glm::vec3 p) {
                const std::uint32_t id = scene.keys()->keyOf[i];
                const glm::dvec3 expected = where(static_cast<int>(id), static_cast<int>(t));
                ASSERT_LT(glm::length(scene.origin() + glm::dvec3(p) - expected), 1e-3) << "atom " << id << " at timestep " << t;
                const std::uint32_t type = typeOfParity.emplace(id % 2, scene.particles().typeOf(i)).first->second;
                ASSERT_EQ(scene.particles().typeOf(i), type) << "atom " << id;
            });
            EXPECT_EQ(typeOfParity.size(), 2u);
            EXPECT_NE(typeOfParity[0], typeOfParity[1]);
        }
        EXPECT_EQ(cache.stats().keptLayouts, keep ? std::uint64_t{kSteps - 1} : 0u);
        cache.clear();
    }
}

TEST_F(TimestepCacheGL, RefusesWhatItCannotOpenAndKeepsServingAFileCutWhileServed) {
    try {
        TimestepCache({{"gone", dir.file("missing.dump")}}, {});
        ADD_FAILURE() << "a missing file loaded";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("data set \"gone\""), std::string::npos) << e.what();
    }
    // A file whose only timestep is cut short is refused, naming the data set and the line.
    std::string cut = timestep(0);
    cut.resize(cut.size() - 20);
    try {
        TimestepCache({{"cut", dir.write("cut.dump", cut)}}, {});
        ADD_FAILURE() << "a truncated file loaded";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("data set \"cut\""), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("line "), std::string::npos) << e.what();
    }

    // The file cut short while the server runs: loads are refused (reading would be SIGBUS),
    // the data set says what happened, and what is held still serves.
    service::TimestepCacheConfig config;
    config.poll = 0ms;  // polled by hand below
    const std::string path = dir.write("run.dump", threeSteps());
    TimestepCache cache({{"run", path}}, config);
    const std::shared_ptr<gl::Scene> first = cache.acquire({0, 0, ""}).scene;
    ASSERT_NE(first, nullptr);
    std::filesystem::resize_file(path, threeSteps().size() / 2);
    const TimestepCache::Lookup lost = settle(cache, {0, 2, ""});
    EXPECT_EQ(lost.state, TimestepCache::State::Failed);
    EXPECT_NE(lost.error.find("cut or rewritten"), std::string::npos) << lost.error;
    EXPECT_EQ(cache.acquire({0, 0, ""}).scene, first);
    cache.clear();
}

TEST_F(TimestepCacheGL, AGrowingDumpGainsItsTimestepsAsEachIsComplete) {
    service::TimestepCacheConfig config;
    config.poll = 0ms;
    const std::string path = dir.write("live.dump", timestep(0) + timestep(100));
    TimestepCache cache({{"live", path}}, config);
    EXPECT_EQ(cache.infos()[0].timesteps, 2u);
    EXPECT_FALSE(cache.infos()[0].following) << "not polled: only by hand";
    const std::uint64_t version = cache.infosVersion();
    cache.pollNow();
    EXPECT_EQ(cache.infosVersion(), version) << "nothing new";

    // A complete timestep and half of the next: the complete one appears.
    const std::string third = timestep(200), fourth = timestep(300);
    append(path, third + fourth.substr(0, fourth.size() / 2));
    cache.pollNow();
    EXPECT_GT(cache.infosVersion(), version);
    EXPECT_EQ(cache.infos()[0].timesteps, 3u);
    EXPECT_EQ(cache.infos()[0].steps, (std::vector<std::uint64_t>{0, 100, 200}));
    TimestepCache::Lookup grown = settle(cache, {0, 2, ""});
    ASSERT_EQ(grown.state, TimestepCache::State::Ready) << grown.error;
    EXPECT_NEAR(minX(*grown.scene), 3.0, 1e-5);
    // Its last line cut inside a number: still not complete.
    append(path, fourth.substr(fourth.size() / 2, fourth.size() / 2 - 3));
    cache.pollNow();
    EXPECT_EQ(cache.infos()[0].timesteps, 3u);
    append(path, fourth.substr(fourth.size() - 3));
    cache.pollNow();
    EXPECT_EQ(cache.infos()[0].timesteps, 4u);
    const TimestepCache::Lookup last = settle(cache, {0, 3, ""});
    ASSERT_EQ(last.state, TimestepCache::State::Ready) << last.error;
    EXPECT_NEAR(minX(*last.scene), 4.0, 1e-5);
    EXPECT_EQ(last.scene->particles().size(), 4u);

    // Rewritten (a run restarted into the same file, longer than before): an error for the
    // data set; what is held still serves.
    const std::uint64_t before = cache.infosVersion();
    {
        std::ofstream out(path, std::ios::binary | std::ios::trunc);
        for (int s = 0; s < 6; ++s) out << timestep(s * 100 + 1000);
    }
    cache.pollNow();
    EXPECT_GT(cache.infosVersion(), before);
    EXPECT_NE(cache.infos()[0].error.find("rewritten"), std::string::npos) << cache.infos()[0].error;
    EXPECT_EQ(cache.infos()[0].timesteps, 4u);
    EXPECT_EQ(cache.acquire({0, 3, ""}).scene, last.scene);
    cache.clear();
}

TEST_F(TimestepCacheGL, AFileATimestepSeriesIsOneDataSetThatGrowsByFiles) {
    dir.write("dump.0.lammpstrj", timestep(0));
    dir.write("dump.1000.lammpstrj", timestep(1000));
    dir.write("dump.200.lammpstrj", timestep(200));  // numbers, not names, order the files
    dir.write("other.0.lammpstrj", timestep(0));
    service::TimestepCacheConfig config;
    config.poll = 0ms;
    TimestepCache cache({{"series", dir.file("dump.*.lammpstrj")}}, config);
    EXPECT_EQ(cache.infos()[0].timesteps, 3u);
    EXPECT_EQ(cache.infos()[0].steps, (std::vector<std::uint64_t>{0, 200, 1000}));
    const TimestepCache::Lookup t2 = settle(cache, {0, 2, "c_pe"});
    ASSERT_EQ(t2.state, TimestepCache::State::Ready) << t2.error;
    EXPECT_NEAR(minX(*t2.scene), 11.0, 1e-5);

    // The newest file half written waits; complete, it joins.
    const std::string next = timestep(1200);
    const std::string path = dir.write("dump.1200.lammpstrj", next.substr(0, next.size() / 2));
    cache.pollNow();
    EXPECT_EQ(cache.infos()[0].timesteps, 3u);
    append(path, next.substr(next.size() / 2));
    cache.pollNow();
    EXPECT_EQ(cache.infos()[0].timesteps, 4u);
    EXPECT_EQ(cache.infos()[0].steps.back(), 1200u);
    ASSERT_EQ(settle(cache, {0, 3, ""}).state, TimestepCache::State::Ready);

    // A file of the series removed: its timestep is lost, said as the data set's error.
    std::filesystem::remove(dir.file("dump.200.lammpstrj"));
    cache.pollNow();
    EXPECT_NE(cache.infos()[0].error.find("dump.200.lammpstrj"), std::string::npos) << cache.infos()[0].error;
    cache.clear();
}

} // namespace
} // namespace glyphcast
