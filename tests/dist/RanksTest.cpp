// glyphcast-render on MPI ranks (mpirun --oversubscribe -np 2 and 3 on llvmpipe) against one
// process: the image IceT composites from the ranks' parts equals the one-process image of the
// same data, bit for bit but for pixels where two ranks' spheres meet at exactly the same depth,
// culling on or off, for several data sets and cameras, a moving one (a camera path) included.

#include "server/encode/ImageFile.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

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
    ToolRun r = runCommand(std::string(GLYPHCAST_RENDER_EXE) + " " + c.args + " --out " + one);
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
                                           Case{"random_side_frames", "--data 'synthetic:random?n=15000' --view side --frames 3" + kSize}),
                         [](const ::testing::TestParamInfo<Case>& p) { return std::string(p.param.name); });

// A moving camera: every frame of a short orbit, each rank's culling carrying its owners from
// one frame to the next, against the one-process frames.
TEST(Ranks, AnOrbitMatchesOneProcessFrameByFrame) {
    test::TempDir dir;
    const std::string path = dir.write("orbit.json", R"({"orbit":{"axis":[0,1,0],"degrees":20,"duration":1}})");
    const std::string args = "--data 'synthetic:fcc?n=20000' --path " + path + " --path-frames 4" + kSize;
    ToolRun r = runCommand(std::string(GLYPHCAST_RENDER_EXE) + " " + args + " --out " + dir.file("one-%02d.png"));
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

// The near/far 1e7 hard case on ranks: spheres from one radius to 10^7 radii away all survive
// the depth map into IceT's order, none rounded to its background.
TEST(Ranks, NearAndFarSpheresSurviveTheComposite) {
    test::TempDir dir;
    std::ofstream xyz(dir.file("nearfar.xyz"));
    xyz << "4\nnear and far\n";
    xyz << "A 0 0 0\nA 0.5 0 -1e6\nA -2e5 1e5 -1e7\nA 3 1 -2\n";
    xyz.close();
    const std::string args = "--data " + dir.file("nearfar.xyz") + " --radius 1 --camera '{\"eye\":[0,0,8],\"target\":[0,0,0],\"up\":[0,1,0],\"fov\":40}'" + kSize;
    ToolRun r = runCommand(std::string(GLYPHCAST_RENDER_EXE) + " " + args + " --out " + dir.file("one.png"));
    ASSERT_EQ(r.status, 0) << r.output;
    r = runCommand(onRanks(2) + " " + args + " --out " + dir.file("two.png"));
    ASSERT_EQ(r.status, 0) << r.output;
    const test::ImageDiff d = test::compareImages(readPng(dir.file("two.png")), readPng(dir.file("one.png")), 0, 0, "ranks-nearfar");
    EXPECT_EQ(d.differing, 0u);
}

} // namespace
} // namespace glyphcast
