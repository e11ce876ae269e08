// glyphcast-render on MPI ranks (mpirun --oversubscribe -np 2 and 3 on llvmpipe) against one
// process: the image IceT composites from the ranks' parts equals the one-process image of the
// same data, bit for bit but for pixels where two ranks' spheres meet at exactly the same depth,
// culling on or off, for several data sets and cameras, a moving one (a camera path) included.

#include "server/encode/ImageFile.h"
#include "tests/support/TestSupport.h"

#include <boost/json.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>
#include <sstream>
#include <thread>

#include <cstdio>
#include <fstream>
#include <ostream>
#include <string>
#include <sys/wait.h>

namespace glyphcast {
namespace {

struct ToolRun {
    int status = -1;
    std::string output;
};

ToolRun runCommand(const std::string& cmd) {
    ToolRun r;
    if (std::FILE* p = popen((cmd + " 2>&1").c_str(), "r")) {
        char buf[4096];
        while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) r.output.append(buf, n);
        const int s = pclose(p);
        r.status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
    }
    return r;
}

// Ranks share this machine's cores: one llvmpipe thread each, shared memory between them.
std::string onRanks(int ranks) {
    return std::string(GLYPHCAST_MPIEXEC) + " --allow-run-as-root --oversubscribe --mca btl self,vader --mca btl_vader_single_copy_mechanism none -x LP_NUM_THREADS=1 -np " +
           std::to_string(ranks) + " " + GLYPHCAST_RENDER_EXE;
}

view::Image readPng(const std::string& path) { return encode::readImageFile(path); }

struct Case {
    const char* name;
    std::string args;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

// Pixels allowed to differ: equal-depth ties between ranks (none seen on these sets).
constexpr std::uint64_t kTiePixels = 0;

class RanksMatchOneProcess : public ::testing::TestWithParam<Case> {};

TEST_P(RanksMatchOneProcess, TwoAndThreeRanks) {
    const Case& c = GetParam();
    test::TempDir dir;
    const std::string one = dir.file("one.png");
    ToolRun r = runCommand(std::string(GLYPHCAST_RENDER_EXE) + " --renderer gl " + c.args + " --out " + one);
    ASSERT_EQ(r.status, 0) << r.output;
    const view::Image expected = readPng(one);
    for (int ranks : {2, 3}) {
        const std::string out = dir.file("ranks" + std::to_string(ranks) + ".png");
        r = runCommand(onRanks(ranks) + " " + c.args + " --out " + out);
        ASSERT_EQ(r.status, 0) << r.output;
        EXPECT_NE(r.output.find("ranks     " + std::to_string(ranks) + ":"), std::string::npos) << r.output;
        const test::ImageDiff d = test::compareImages(readPng(out), expected, 0, kTiePixels, std::string("ranks-") + c.name + "-" + std::to_string(ranks));
        EXPECT_LE(d.differing, kTiePixels) << c.name << " on " << ranks << " ranks: " << d.differing << " pixels differ, by up to " << d.largest;
    }
}

const std::string kSize = " --size 160x120";

INSTANTIATE_TEST_SUITE_P(Stills, RanksMatchOneProcess,
                         ::testing::Values(Case{"crack_front", "--data 'synthetic:crack?n=20000'" + kSize},
                                           Case{"crack_iso_no_culling", "--data 'synthetic:crack?n=20000' --view iso --culling none" + kSize},
                                           Case{"ablation_top_ao_outline", "--data 'synthetic:ablation?n=20000' --view top --ao --outline" + kSize},
                                           Case{"random_side_frames", "--data 'synthetic:random?n=15000' --view side --frames 3" + kSize},
                                           Case{"crack_radial_column", "--data 'synthetic:crack?n=20000' --view iso --colour-by radial --colour-map coolwarm" + kSize},
                                           Case{"crack_iso_shared_occluders", "--data 'synthetic:crack?n=20000' --view iso --frames 3 --shared-occluders" + kSize},
                                           Case{"ablation_ao_shared_occluders", "--data 'synthetic:ablation?n=20000' --view front --ao --frames 3 --shared-occluders" + kSize}),
                         [](const ::testing::TestParamInfo<Case>& p) { return std::string(p.param.name); });

// The CPU renderer on ranks: each ray casts its region, IceT composites the layers, rank 0 shades
// them on GL where one process shades on the host: the same picture but for one level of the
// shading's rounding, a few silhouette pixels, and ties.
TEST(Ranks, TheCpuRendererOnRanksDrawsOneProcessPicture) {
    test::TempDir dir;
    for (const std::string& args : {"--data 'synthetic:crack?n=20000' --view iso" + kSize, "--data 'synthetic:ablation?n=20000' --view top --ao --outline" + kSize}) {
        ToolRun r = runCommand(std::string(GLYPHCAST_RENDER_EXE) + " --renderer cpu " + args + " --out " + dir.file("one.png"));
        ASSERT_EQ(r.status, 0) << r.output;
        r = runCommand(onRanks(2) + " --renderer cpu --cpu-threads 1 " + args + " --out " + dir.file("ranks.png"));
        ASSERT_EQ(r.status, 0) << r.output;
        EXPECT_NE(r.output.find("ranks     2:"), std::string::npos) << r.output;
        const test::ImageDiff d = test::compareImages(readPng(dir.file("ranks.png")), readPng(dir.file("one.png")), 3, 40, "ranks-cpu");
        EXPECT_LE(d.differing, 40u) << args << ": " << d.differing << " pixels differ, by up to " << d.largest;
    }
}

// A moving camera: every frame of a short orbit, each rank's culling carrying its owners from
// one frame to the next, against the one-process frames.
TEST(Ranks, AnOrbitMatchesOneProcessFrameByFrame) {
    test::TempDir dir;
    const std::string path = dir.write("orbit.json", R"({"orbit":{"axis":[0,1,0],"degrees":20,"duration":1}})");
    const std::string args = "--data 'synthetic:fcc?n=20000' --path " + path + " --path-frames 4" + kSize;
    ToolRun r = runCommand(std::string(GLYPHCAST_RENDER_EXE) + " --renderer gl " + args + " --out " + dir.file("one-%02d.png"));
    ASSERT_EQ(r.status, 0) << r.output;
    r = runCommand(onRanks(2) + " " + args + " --out " + dir.file("two-%02d.png"));
    ASSERT_EQ(r.status, 0) << r.output;
    for (int k = 0; k < 4; ++k) {
        char name[16];
        std::snprintf(name, sizeof name, "%02d.png", k);
        const test::ImageDiff d = test::compareImages(readPng(dir.file(std::string("two-") + name)), readPng(dir.file(std::string("one-") + name)), 0, kTiePixels,
                                                      "ranks-orbit-" + std::to_string(k));
        EXPECT_LE(d.differing, kTiePixels) << "frame " << k;
    }
}

// A LAMMPS dump as simulations write it, but hard on shares: element names met first in its
// last rows, an element that is no element (a colour by its place in the table), radii of its
// own, ids, a NaN row, a colour column.
std::string elementDump(std::size_t atoms) {
    std::string s = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n" + std::to_string(atoms) +
                    "\nITEM: BOX BOUNDS pp pp pp\n0 60\n0 30\n0 30\nITEM: ATOMS id element x y z radius c_pe\n";
    char line[160];
    for (std::size_t i = 0; i < atoms; ++i) {
        const double t = static_cast<double>(i);
        const char* e = i < atoms / 2 ? (i % 3 ? "C" : "O") : i < 3 * atoms / 4 ? (i % 2 ? "Xq" : "C") : (i % 5 ? "Fe" : "H");
        if (i == atoms / 3) std::snprintf(line, sizeof line, "%zu N nan 1 1 0.5 -2\n", i + 1);
        else
            std::snprintf(line, sizeof line, "%zu %s %.4f %.4f %.4f %.3f %.5f\n", i + 1, e, std::fmod(t * 0.6180339887, 1.0) * 60, std::fmod(t * 0.7548776662, 1.0) * 30,
                          std::fmod(t * 0.5698402910, 1.0) * 30, 0.4 + 0.3 * std::fmod(t * 0.41421356, 1.0), std::sin(0.001 * t));
        s += line;
    }
    return s;
}

// Each rank reads its share of the file's rows (a byte range of the dump's atom lines, a run of
// the MMPLD frame's particles), not the whole file, and the image is still the one process's.
TEST(Ranks, RanksReadingTheirSharesOfTheFileDrawTheOneProcessImage) {
    test::TempDir dir;
    const std::string dump = dir.write("elements.lammpstrj", elementDump(20000));
    const std::string mmpld = dir.file("crack.mmpld");
    ToolRun r = runCommand(std::string(GLYPHCAST_BENCH_EXE) + " trajectory --format mmpld --particles 20000 --timesteps 2 --out " + mmpld);
    ASSERT_EQ(r.status, 0) << r.output;
    struct ShareCase {
        Case c;
        std::vector<int> ranks;
    };
    const std::vector<ShareCase> cases{{{"lammps_elements", "--data " + dump + " --view iso" + kSize}, {2, 3}},
                                       {{"lammps_colour", "--data " + dump + " --view front --colour-by c_pe --ao" + kSize}, {2}},
                                       {{"mmpld_second_frame", "--data '" + mmpld + "?frame=1' --view side" + kSize}, {3}}};
    for (const auto& [c, rankCounts] : cases) {
        const std::string one = dir.file(std::string(c.name) + "-one.png");
        r = runCommand(std::string(GLYPHCAST_RENDER_EXE) + " --renderer gl " + c.args + " --out " + one);
        ASSERT_EQ(r.status, 0) << r.output;
        for (int ranks : rankCounts) {
            const std::string out = dir.file(std::string(c.name) + "-" + std::to_string(ranks) + ".png");
            r = runCommand(onRanks(ranks) + " " + c.args + " --out " + out);
            ASSERT_EQ(r.status, 0) << r.output;
            EXPECT_NE(r.output.find("each read its share of the rows"), std::string::npos) << r.output;
            const test::ImageDiff d = test::compareImages(readPng(out), readPng(one), 0, kTiePixels, std::string("ranks-share-") + c.name + "-" + std::to_string(ranks));
            EXPECT_LE(d.differing, kTiePixels) << c.name << " on " << ranks << " ranks";
        }
    }
}

// A bad row in one rank's share fails every rank with that row's error, and nothing hangs.
TEST(Ranks, ABadRowInOneSharesStopsEveryRankWithItsError) {
    test::TempDir dir;
    std::string dump = elementDump(3000);
    const std::size_t at = dump.find("\n2500 ") + 1;
    dump.replace(at, dump.find('\n', at) - at, "2500 C 1 one 1 0.5 0");
    const std::string path = dir.write("bad.lammpstrj", dump);
    const ToolRun r = runCommand(onRanks(2) + " --data " + path + kSize + " --out " + dir.file("bad.png"));
    EXPECT_NE(r.status, 0);
    EXPECT_NE(r.output.find("byte " + std::to_string(at)), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("cannot parse \"one\""), std::string::npos) << r.output;
}

// The total of "glyphs ... N in all" on a frame line of glyphcast-render on ranks.
double glyphsInAll(const std::string& output) {
    const std::size_t at = output.rfind(" in all,");
    if (at == std::string::npos) return -1;
    const std::size_t from = output.rfind(' ', at - 1);
    return std::stod(output.substr(from + 1, at - from - 1));
}

// Ranks that cull for each other: looking along the split, the back rank's glyphs hide behind
// the front rank's, and with the occluders shared it draws next to none of them; the image is
// the same either way, and the same as one process's.
TEST(Ranks, RanksCullWhatOtherRanksHideAndTheImageStaysTheSame) {
    test::TempDir dir;
    // The crack slab is widest along x: the first cut is across x, and this camera looks along it.
    const std::string args = "--data 'synthetic:crack?n=20000' --camera '{\"eye\":[-400,40,20],\"target\":[75,38,18],\"up\":[0,1,0],\"fov\":30}' --frames 3" + kSize;
    ToolRun r = runCommand(std::string(GLYPHCAST_RENDER_EXE) + " --renderer gl " + args + " --out " + dir.file("one.png"));
    ASSERT_EQ(r.status, 0) << r.output;
    const ToolRun shared = runCommand(onRanks(2) + " " + args + " --shared-occluders --out " + dir.file("shared.png"));
    ASSERT_EQ(shared.status, 0) << shared.output;
    const ToolRun plain = runCommand(onRanks(2) + " " + args + " --out " + dir.file("plain.png"));
    ASSERT_EQ(plain.status, 0) << plain.output;
    const double withShare = glyphsInAll(shared.output), without = glyphsInAll(plain.output);
    ASSERT_GT(withShare, 0) << shared.output;
    EXPECT_LT(withShare, 0.75 * without) << "shared " << withShare << " glyphs, plain sort-last " << without;
    EXPECT_EQ(test::compareImages(readPng(dir.file("shared.png")), readPng(dir.file("one.png")), 0, 0, "ranks-shared").differing, 0u);
    EXPECT_EQ(test::compareImages(readPng(dir.file("plain.png")), readPng(dir.file("one.png")), 0, 0, "ranks-plain").differing, 0u);
}

// The near/far 1e7 hard case on ranks: spheres from one radius to 10^7 radii away all survive
// the depth map into IceT's order, none rounded to its background.
TEST(Ranks, NearAndFarSpheresSurviveTheComposite) {
    test::TempDir dir;
    std::ofstream xyz(dir.file("nearfar.xyz"));
    xyz << "4\nnear and far\n";
    xyz << "A 0 0 0\nA 0.5 0 -1e6\nA -2e5 1e5 -1e7\nA 3 1 -2\n";
    xyz.close();
    const std::string args = "--data " + dir.file("nearfar.xyz") + " --radius 1 --camera '{\"eye\":[0,0,8],\"target\":[0,0,0],\"up\":[0,1,0],\"fov\":40}'" + kSize;
    ToolRun r = runCommand(std::string(GLYPHCAST_RENDER_EXE) + " --renderer gl " + args + " --out " + dir.file("one.png"));
    ASSERT_EQ(r.status, 0) << r.output;
    r = runCommand(onRanks(2) + " " + args + " --out " + dir.file("two.png"));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("each read its share of the rows"), std::string::npos) << r.output;  // an XYZ file's byte ranges
    const test::ImageDiff d = test::compareImages(readPng(dir.file("two.png")), readPng(dir.file("one.png")), 0, 0, "ranks-nearfar");
    EXPECT_EQ(d.differing, 0u);
}

} // namespace
} // namespace glyphcast

namespace glyphcast {
namespace {

// glyphcast-server on 2 ranks: a still over HTTP equals one process's image of the same camera,
// WebSocket viewers get their frames without errors, and /api/stats shows each rank's part.
class RankServer : public ::testing::Test {
protected:
    // The ranks share their occluders here: the server's whole path, that included.
    void SetUp() override { port = start(onServerRanks(2) + " --shared-occluders", "ranks"); }
    // Starts a server (`launcher`: mpirun ... glyphcast-server, or glyphcast-server) on a free
    // port; its output goes to TAG.out and TAG.err. Returns the port (0: it did not start).
    int start(const std::string& launcher, const std::string& tag, const std::string& data = "'synthetic:crack?n=20000'") {
        const std::string out = dir.file(tag + ".out");
        // The GL engine everywhere: ranks draw with it, and one process is compared with them.
        const std::string command = launcher + " --renderer gl --data " + data + " --port 0 --token none --jobs-dir none > " + out + " 2> " +
                                    dir.file(tag + ".err") + " & echo $! > " + dir.file(tag + ".pid");
        EXPECT_EQ(std::system(command.c_str()), 0);
        tags.push_back(tag);
        for (int i = 0; i < 600; ++i) {
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
            std::ifstream in(out);
            std::string line;
            while (std::getline(in, line))
                if (const auto at = line.find("on 127.0.0.1:"); at != std::string::npos) return std::stoi(line.substr(at + 13));
        }
        ADD_FAILURE() << tag << " did not start: " << slurp(dir.file(tag + ".err"));
        return 0;
    }
    void TearDown() override {
        for (const std::string& tag : tags) {
            std::ifstream pid(dir.file(tag + ".pid"));
            int p = 0;
            if (pid >> p && p > 0)
                std::system(("kill -TERM " + std::to_string(p) + "; for i in $(seq 100); do kill -0 " + std::to_string(p) + " 2>/dev/null || break; sleep 0.1; done").c_str());
            const std::string err = slurp(dir.file(tag + ".err"));
            // Rank 0 stopped the other ranks' loops: none died under a signal or an abort.
            EXPECT_EQ(err.find("MPI_ABORT"), std::string::npos) << err;
            EXPECT_EQ(err.find("exited on signal"), std::string::npos) << err;
        }
    }
    static std::string onServerRanks(int ranks) {
        std::string launcher = onRanks(ranks);
        return launcher.replace(launcher.rfind(GLYPHCAST_RENDER_EXE), std::string(GLYPHCAST_RENDER_EXE).size(), GLYPHCAST_SERVER_EXE);
    }
    static std::string slurp(const std::string& path) {
        std::ifstream in(path);
        std::stringstream s;
        s << in.rdbuf();
        return s.str();
    }
    // POSTs `body` to `target` (Debian's python, as the loader tests use it) into `file`.
    int post(const std::string& target, const std::string& body, const std::string& file) const {
        const std::string script = dir.write("post.py", "import sys, urllib.request\n"
                                                        "r = urllib.request.urlopen(urllib.request.Request(sys.argv[1], data=sys.argv[2].encode(), method='POST'))\n"
                                                        "open(sys.argv[3], 'wb').write(r.read())\n");
        return std::system((std::string(GLYPHCAST_PYTHON) + " " + script + " http://127.0.0.1:" + std::to_string(port) + target + " '" + body + "' " + file).c_str());
    }
    // The pick answers of a bare WebSocket viewer of `camera` at 200 x 150 on the server at
    // `port` for each of `points` ("x,y x,y ...", fractions of the view).
    static boost::json::array picks(int port, const std::string& camera, const std::string& points) {
        const ToolRun r = runCommand(std::string(GLYPHCAST_PYTHON) + " " + GLYPHCAST_WS_PICK + " " + std::to_string(port) + " 200 150 '" + camera + "' " + points);
        EXPECT_EQ(r.status, 0) << r.output;
        return r.status == 0 ? boost::json::parse(r.output).as_array() : boost::json::array{};
    }
    int get(const std::string& target, const std::string& file) const {
        const std::string script = dir.write("get.py", "import sys, urllib.request\nopen(sys.argv[2], 'wb').write(urllib.request.urlopen(sys.argv[1]).read())\n");
        return std::system((std::string(GLYPHCAST_PYTHON) + " " + script + " http://127.0.0.1:" + std::to_string(port) + target + " " + file).c_str());
    }
    test::TempDir dir;
    std::vector<std::string> tags;
    int port = 0;
};

TEST_F(RankServer, AStillEqualsOneProcessAndViewersGetFrames) {
    const std::string camera = R"({"eye":[40,30,160],"target":[40,20,10],"up":[0,1,0],"fov":35})";
    ASSERT_EQ(post("/api/render", R"({"dataset":"crack","width":160,"height":120,"format":"png","camera":)" + camera + "}", dir.file("still.png")), 0);
    const ToolRun one = runCommand(std::string(GLYPHCAST_RENDER_EXE) + " --renderer gl --data 'synthetic:crack?n=20000' --size 160x120 --camera '" + camera + "' --out " + dir.file("one.png"));
    ASSERT_EQ(one.status, 0) << one.output;
    const test::ImageDiff d = test::compareImages(readPng(dir.file("still.png")), readPng(dir.file("one.png")), 0, 0, "rank-server-still");
    EXPECT_EQ(d.differing, 0u);

    const std::string json = dir.file("load.json");
    const std::string load = std::string(GLYPHCAST_LOADTEST_EXE) + " --url ws://127.0.0.1:" + std::to_string(port) + "/ws --clients 2 --duration 2 --size 96x72 --json " +
                             json + " > /dev/null";
    ASSERT_EQ(std::system(load.c_str()), 0) << load;
    const boost::json::object result = boost::json::parse(slurp(json)).at("result").as_object();
    EXPECT_EQ(result.at("errors").as_int64(), 0);
    for (const boost::json::value& c : result.at("per_client").as_array()) EXPECT_GT(c.at("frames").as_int64(), 0) << boost::json::serialize(c);

    ASSERT_EQ(get("/api/stats", dir.file("stats.json")), 0);
    const boost::json::object stats = boost::json::parse(slurp(dir.file("stats.json"))).as_object();
    ASSERT_TRUE(stats.contains("ranks")) << boost::json::serialize(stats);
    const boost::json::array& ranks = stats.at("ranks").as_array();
    ASSERT_EQ(ranks.size(), 2u);
    std::int64_t particles = 0;
    for (const boost::json::value& r : ranks) {
        particles += r.at("particles").as_int64();
        EXPECT_GT(r.at("render_ms").at("p50").as_double(), 0.0);
        EXPECT_GT(r.at("glyphs_drawn_p50").as_double(), 0.0);
    }
    EXPECT_EQ(particles, 20000);  // the ranks' parts are the whole set, each particle once
    EXPECT_GT(stats.at("composite").at("ms").at("p50").as_double(), 0.0);
    // The data set as clients see it is the whole set, not rank 0's part.
    ASSERT_EQ(get("/api/datasets", dir.file("datasets.json")), 0);
    EXPECT_EQ(boost::json::parse(slurp(dir.file("datasets.json"))).at("datasets").at(0).at("particles").as_int64(), 20000);
}

// A pick on ranks names the particle one process names at the same pixel: those of rank 0's
// part and those another rank describes (the left and right of the slab, split across x). And a
// still coloured by a column (each rank's part of it, with the whole timestep's range) equals one
// process's.
TEST_F(RankServer, PicksAndColouredStillsMatchOneProcess) {
    const int single = start(GLYPHCAST_SERVER_EXE, "one");
    ASSERT_NE(single, 0);
    const std::string camera = R"({"eye":[40,30,160],"target":[40,20,10],"up":[0,1,0],"fov":35})";
    const std::string still = R"({"dataset":"crack","width":160,"height":120,"format":"png","colourBy":"radial","colourMap":"coolwarm","camera":)" + camera + "}";
    ASSERT_EQ(post("/api/render", still, dir.file("ranks-radial.png")), 0);
    const int ranksPort = port;
    port = single;
    ASSERT_EQ(post("/api/render", still, dir.file("one-radial.png")), 0);
    port = ranksPort;
    EXPECT_EQ(test::compareImages(readPng(dir.file("ranks-radial.png")), readPng(dir.file("one-radial.png")), 0, 0, "rank-server-radial").differing, 0u);
    const std::string points = "0.2,0.5 0.35,0.45 0.5,0.5 0.65,0.55 0.8,0.5 0.02,0.02";
    const boost::json::array ranks = picks(port, camera, points), one = picks(single, camera, points);
    ASSERT_EQ(ranks.size(), 6u);
    ASSERT_EQ(one.size(), 6u);
    int hits = 0;
    double lowest = 1e9, highest = -1e9;  // x of the picked centres
    for (std::size_t i = 0; i < ranks.size(); ++i) {
        const boost::json::object& a = ranks[i].as_object();
        const boost::json::object& b = one[i].as_object();
        ASSERT_EQ(a.at("hit").as_bool(), b.at("hit").as_bool()) << boost::json::serialize(a) << " vs " << boost::json::serialize(b);
        if (!a.at("hit").as_bool()) continue;
        ++hits;
        EXPECT_EQ(a.at("id"), b.at("id")) << i;
        EXPECT_EQ(a.at("typeName"), b.at("typeName")) << i;
        EXPECT_EQ(a.at("position"), b.at("position")) << i;
        EXPECT_EQ(a.at("radius"), b.at("radius")) << i;
        const double x = a.at("position").as_array().at(0).to_number<double>();
        lowest = std::min(lowest, x);
        highest = std::max(highest, x);
    }
    EXPECT_GE(hits, 4);  // the corner is background; the rest hit spheres
    // Two picked particles highlighted (one each side of the cut: rank 0's and rank 1's), in the
    // still that follows: the same image as one process's.
    for (int p : {port, single}) {
        const std::string file = dir.file("highlight-" + std::to_string(p) + ".png");
        const ToolRun r = runCommand("WS_PICK_STILL=" + file + " " + GLYPHCAST_PYTHON + " " + GLYPHCAST_WS_PICK + " " + std::to_string(p) + " 200 150 '" + camera + "' 0.2,0.5 0.8,0.5");
        ASSERT_EQ(r.status, 0) << r.output;
    }
    const view::Image lit = readPng(dir.file("highlight-" + std::to_string(port) + ".png"));
    EXPECT_EQ(test::compareImages(lit, readPng(dir.file("highlight-" + std::to_string(single) + ".png")), 0, 0, "rank-server-highlight").differing, 0u);
    // And the highlight is drawn: the still of a pick of the background (nothing highlighted)
    // differs from it.
    const std::string plain = dir.file("plain.png");
    const ToolRun r = runCommand("WS_PICK_STILL=" + plain + " " + GLYPHCAST_PYTHON + " " + GLYPHCAST_WS_PICK + " " + std::to_string(port) + " 200 150 '" + camera + "' 0.02,0.02");
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_GT(test::compareImages(lit, readPng(plain), 0, 1u << 30, "rank-server-unlit").differing, 20u);
    // Both sides of the cut across x (the slab spans about 0..75): rank 0's part and rank 1's.
    EXPECT_LT(lowest, 30.0);
    EXPECT_GT(highest, 45.0);
}

// The server on ranks with a trajectory the ranks read in shares (a LAMMPS dump, every rank
// its byte range of each timestep's atom lines, then the exchange): stills of the first and the
// last timestep equal one process's, the ranks' parts add up to the timestep, and a pick names
// the particle by the file's id as one process does.
// A 3-timestep LAMMPS trajectory of 20000 atoms (glyphcast-bench trajectory), no server yet.
class RankServerTrajectory : public RankServer {
protected:
    void SetUp() override {
        trajectory = dir.file("traj.lammpstrj");
        const ToolRun r = runCommand(std::string(GLYPHCAST_BENCH_EXE) + " trajectory --particles 20000 --timesteps 3 --out " + trajectory);
        ASSERT_EQ(r.status, 0) << r.output;
    }
    std::string trajectory;
};

class RankServerShares : public RankServerTrajectory {
protected:
    void SetUp() override {
        RankServerTrajectory::SetUp();
        port = start(onServerRanks(2), "ranks", "traj=" + trajectory);
    }
};

TEST_F(RankServerShares, EveryTimestepIsReadInSharesAndDrawnAsOneProcessDrawsIt) {
    ASSERT_NE(port, 0);
    const int single = start(GLYPHCAST_SERVER_EXE, "one", "traj=" + trajectory);
    ASSERT_NE(single, 0);
    const int ranksPort = port;
    const std::string camera = R"({"eye":[40,30,160],"target":[40,20,10],"up":[0,1,0],"fov":35})";
    for (int t : {2, 0}) {
        const std::string still = R"({"dataset":"traj","timestep":)" + std::to_string(t) + R"(,"width":160,"height":120,"format":"png","camera":)" + camera + "}";
        port = ranksPort;
        ASSERT_EQ(post("/api/render", still, dir.file("ranks-" + std::to_string(t) + ".png")), 0);
        port = single;
        ASSERT_EQ(post("/api/render", still, dir.file("one-" + std::to_string(t) + ".png")), 0);
        EXPECT_EQ(test::compareImages(readPng(dir.file("ranks-" + std::to_string(t) + ".png")), readPng(dir.file("one-" + std::to_string(t) + ".png")), 0, 0,
                                      "rank-server-share-" + std::to_string(t))
                      .differing,
                  0u)
            << "timestep " << t;
    }
    port = ranksPort;
    ASSERT_EQ(get("/api/stats", dir.file("stats.json")), 0);
    const boost::json::object stats = boost::json::parse(slurp(dir.file("stats.json"))).as_object();
    std::int64_t particles = 0;
    for (const boost::json::value& r : stats.at("ranks").as_array()) particles += r.at("particles").as_int64();
    EXPECT_EQ(particles, 20000);
    // Picks (on the first timestep, where a viewer starts) name the file's ids, as one process.
    const std::string points = "0.3,0.5 0.5,0.5 0.7,0.5";
    const boost::json::array ranks = picks(ranksPort, camera, points), one = picks(single, camera, points);
    ASSERT_EQ(ranks.size(), one.size());
    int hits = 0;
    for (std::size_t i = 0; i < ranks.size(); ++i) {
        const boost::json::object& a = ranks[i].as_object();
        const boost::json::object& b = one[i].as_object();
        ASSERT_EQ(a.at("hit").as_bool(), b.at("hit").as_bool()) << boost::json::serialize(a) << " vs " << boost::json::serialize(b);
        if (!a.at("hit").as_bool()) continue;
        ++hits;
        for (const char* field : {"id", "idKind", "typeName", "position", "radius"}) EXPECT_EQ(a.at(field), b.at(field)) << field << " of pick " << i;
    }
    EXPECT_GE(hits, 2);
    const std::string log = slurp(dir.file("ranks.err")) + slurp(dir.file("ranks.out"));
    EXPECT_NE(log.find("reading its share of each timestep"), std::string::npos) << log;
}

// A rank whose cache dropped a timestep that rank 0's still holds asks rank 0 to order its load
// again: rank 1 gets a 1 MB cache (MPMD: each rank its own command line), rank 0 the default, so
// a still of timestep 1 after timesteps 2 and 0 finds it on rank 0 only. The still is still one
// process's.
TEST_F(RankServerTrajectory, ARankMissingATimestepAsksRankZeroToLoadItAgain) {
    const std::string server = GLYPHCAST_SERVER_EXE;
    std::string launcher = onServerRanks(1);
    launcher += " --data traj=" + trajectory + " --port 0 --token none --jobs-dir none : -np 1 " + server + " --cache-mb 1";
    const int uneven = start(launcher, "uneven", "traj=" + trajectory);
    ASSERT_NE(uneven, 0);
    const int single = start(GLYPHCAST_SERVER_EXE, "one", "traj=" + trajectory);
    ASSERT_NE(single, 0);
    const std::string camera = R"({"eye":[40,30,160],"target":[40,20,10],"up":[0,1,0],"fov":35})";
    auto still = [&](int at, int t, const std::string& file) {
        port = at;
        return post("/api/render", R"({"dataset":"traj","timestep":)" + std::to_string(t) + R"(,"width":96,"height":72,"format":"png","camera":)" + camera + "}", file);
    };
    for (int t : {1, 2, 0}) ASSERT_EQ(still(uneven, t, dir.file("walk.png")), 0) << t;
    ASSERT_EQ(still(uneven, 1, dir.file("again.png")), 0);
    ASSERT_EQ(still(single, 1, dir.file("one.png")), 0);
    EXPECT_EQ(test::compareImages(readPng(dir.file("again.png")), readPng(dir.file("one.png")), 0, 0, "rank-server-asked").differing, 0u);
    const std::string log = slurp(dir.file("uneven.err")) + slurp(dir.file("uneven.out"));
    EXPECT_NE(log.find("rank 1: timestep 1 of data set 0 is not held here; asking rank 0 to load it again"), std::string::npos) << log;
}

} // namespace
} // namespace glyphcast
