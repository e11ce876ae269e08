// H5MD trajectories written by tests/renderer/write_trajectories.py (h5py, following H5MD 1.1)
// beside a LAMMPS text dump of the same run: the loader's positions, types, ids and colours
// equal the text's within its 6 printed digits.
#include "renderer/data/ParticleSource.h"
#include "tests/renderer/LoaderTestUtil.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <map>

namespace glyphcast {
namespace {

using test::loadError;

// The files write_trajectories.py writes for h5md, once for the suite.
class H5md : public test::WrittenTrajectories {
protected:
    static void SetUpTestSuite() { write("h5md"); }
    static void TearDownTestSuite() { clear(); }
};

using test::expectSameRun;
using test::openOrThrow;

data::ParticleSet load(data::ParticleSource& s, std::size_t frame, const std::string& colourBy) { return test::loadKeyed(s, frame, colourBy); }

TEST_F(H5md, PositionsTypesIdsAndColoursAreTheTextDumpsOfTheSameRun) {
    std::filesystem::copy_file(file("traj.h5md"), file("traj.data"));  // recognised by content
    auto h = openOrThrow(file("traj.data"));
    auto text = openOrThrow(file("traj.lammpstrj"));
    EXPECT_EQ(h->format(), "h5md");
    ASSERT_EQ(h->frameCount(), 4u);
    const std::vector<std::string> names = h->attributeNames();
    EXPECT_NE(std::find(names.begin(), names.end(), "charge"), names.end());
    EXPECT_EQ(std::find(names.begin(), names.end(), "velocity"), names.end()) << "a vector is no colour";
    for (std::size_t f = 0; f < 4; ++f) {
        EXPECT_EQ(h->frameLabel(f).step, 1000 + 50 * f);
        ASSERT_TRUE(h->frameLabel(f).time.has_value());
        EXPECT_NEAR(*h->frameLabel(f).time, 0.005 * (1000 + 50 * f), 1e-12);
        SCOPED_TRACE("frame " + std::to_string(f));
        expectSameRun(load(*h, f, "charge"), load(*text, f, "q"));
    }
    // Type radii: the touching radius of the box's density, as for the text dump.
    EXPECT_NEAR(load(*h, 0, "").types[0].radius, load(*text, 0, "").types[0].radius, 1e-4);
}

TEST_F(H5md, FixedIntervalLabelsZeroBasedSpeciesAndNoIds) {
    auto h = openOrThrow(file("fixed.h5md"));
    auto text = openOrThrow(file("traj.lammpstrj"));
    ASSERT_EQ(h->frameCount(), 4u);
    EXPECT_EQ(h->frameLabel(2).step, 1100u);
    EXPECT_NEAR(*h->frameLabel(2).time, 5.5, 1e-12);
    const data::ParticleSet first = load(*text, 0, "");
    for (std::size_t f : {0u, 3u}) {
        const data::ParticleSet s = load(*h, f, "");
        ASSERT_EQ(s.size(), 500u);
        EXPECT_EQ(s.keys[7], 7u) << "without ids, a particle's key is its place";
        EXPECT_EQ(s.types[s.typeOf(0)].name.rfind("species ", 0), 0u);
        // Rows keep the first frame's atom order: row i is the atom the text lists i-th there.
        const data::ParticleSet t = load(*text, f, "");
        std::map<std::uint32_t, glm::vec3> byId;
        for (std::size_t i = 0; i < t.size(); ++i) byId[t.keys[i]] = t.positions[i];
        double worst = 0;
        for (std::size_t i = 0; i < s.size(); ++i) worst = std::max(worst, static_cast<double>(glm::length(s.positions[i] - byId[first.keys[i]])));
        EXPECT_LT(worst, 1e-4);
    }
}

TEST_F(H5md, BadFilesSayWhatIsWrong) {
    EXPECT_NE(loadError(file("plain.h5")).find("no /h5md group"), std::string::npos) << loadError(file("plain.h5"));
    EXPECT_NE(loadError(file("flat.h5md")).find("position/value is [2][10][2], expected [frames][N][3]"), std::string::npos) << loadError(file("flat.h5md"));
    EXPECT_NE(loadError(file("lying.h5md")).find("species is [9], expected [10]"), std::string::npos) << loadError(file("lying.h5md"));
    EXPECT_NE(loadError(file("traj.h5md") + "?group=solvent").find("no particle group /particles/solvent"), std::string::npos);
    EXPECT_NE(loadError(file("traj.h5md") + "?colour=velocity").find("no such scalar element"), std::string::npos);
    // Cut short, as a copy that did not finish: HDF5 cannot open it; said so.
    const auto size = std::filesystem::file_size(file("traj.h5md"));
    std::filesystem::copy_file(file("traj.h5md"), file("cut.h5md"));
    std::filesystem::resize_file(file("cut.h5md"), size / 2);
    const std::string cut = loadError(file("cut.h5md"));
    EXPECT_TRUE(cut.find("cannot open as HDF5") != std::string::npos || cut.find("cannot read") != std::string::npos) << cut;
}

TEST_F(H5md, LoaderThreadsLoadTimestepsSideBySide) {
    auto src = openOrThrow(file("traj.h5md"));
    test::expectConcurrentLoadsAgree(*src, 4, "charge");
}

} // namespace
} // namespace glyphcast
