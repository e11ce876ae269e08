// AMBER NetCDF trajectories written by tests/renderer/write_trajectories.py (python3-netcdf4,
// following the AMBER convention with LAMMPS's per-atom extensions) beside a LAMMPS text dump of
// the same run: positions, types, ids and colours equal the text's within its printed digits.
#include "renderer/data/ParticleSource.h"
#include "tests/renderer/LoaderTestUtil.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>

namespace glyphcast {
namespace {

using test::loadError;

// The files write_trajectories.py writes for netcdf, once for the suite.
class AmberNetcdf : public test::WrittenTrajectories {
protected:
    static void SetUpTestSuite() { write("netcdf"); }
    static void TearDownTestSuite() { clear(); }
};

using test::expectSameRun;
using test::openOrThrow;

data::ParticleSet load(data::ParticleSource& s, std::size_t frame, const std::string& colourBy) { return test::loadKeyed(s, frame, colourBy); }

TEST_F(AmberNetcdf, EveryVariantIsTheTextDumpOfTheSameRun) {
    auto text = openOrThrow(file("traj.lammpstrj"));
    for (const char* name : {"traj.nc", "traj4.nc", "scaled.nc"}) {
        SCOPED_TRACE(name);
        std::filesystem::copy_file(file(name), file(std::string(name) + ".bin"));  // recognised by content
        auto nc = openOrThrow(file(std::string(name) + ".bin"));
        EXPECT_EQ(nc->format(), "netcdf");
        ASSERT_EQ(nc->frameCount(), 4u);
        EXPECT_EQ(nc->followable(), std::string(name) != "traj4.nc") << "classic files are followed, netCDF-4 is not";
        const std::vector<std::string> names = nc->attributeNames();
        EXPECT_NE(std::find(names.begin(), names.end(), "q"), names.end());
        EXPECT_EQ(std::find(names.begin(), names.end(), "velocities"), names.end());
        for (std::size_t f = 0; f < 4; ++f) {
            ASSERT_TRUE(nc->frameLabel(f).time.has_value());
            EXPECT_NEAR(*nc->frameLabel(f).time, 0.005 * (1000 + 50 * f), 1e-4);
            SCOPED_TRACE("frame " + std::to_string(f));
            expectSameRun(load(*nc, f, "q"), load(*text, f, "q"));
        }
        EXPECT_NEAR(load(*nc, 0, "").types[0].radius, load(*text, 0, "").types[0].radius, 1e-4) << "the cell's touching radius";
    }
}

TEST_F(AmberNetcdf, AClassicFileStillBeingWrittenGainsItsFrames) {
    auto nc = openOrThrow(file("grow.nc"));
    ASSERT_EQ(nc->frameCount(), 2u);
    const std::string cmd = std::string(GLYPHCAST_PYTHON " " GLYPHCAST_TRAJECTORY_WRITER " netcdf-append ") + dir().path().string();
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    EXPECT_EQ(nc->refresh(), 1u);
    const data::ParticleSet s = load(*nc, 2, "");
    EXPECT_EQ(s.size(), 500u);
    EXPECT_EQ(s.keys[3], 3u) << "without ids, a particle's key is its place";
    EXPECT_EQ(s.types.size(), 1u);
}

TEST_F(AmberNetcdf, BadFilesSayWhatIsWrong) {
    EXPECT_NE(loadError(file("other.nc")).find("not an AMBER NetCDF trajectory (its Conventions attribute is \"CF-1.8\""), std::string::npos)
        << loadError(file("other.nc"));
    EXPECT_NE(loadError(file("flat.nc")).find("coordinates is not [frame][atom][spatial]"), std::string::npos) << loadError(file("flat.nc"));
    EXPECT_NE(loadError(file("traj.nc") + "?colour=velocities").find("no such per-atom variable"), std::string::npos);
    // A header that claims 2^31 dimensions: refused before libnetcdf allocates for them.
    {
        std::ifstream in(file("traj.nc"), std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(in)), {});
        bytes[12] = 0x7f, bytes[13] = bytes[14] = bytes[15] = static_cast<char>(0xff);
        std::ofstream(file("lying.nc"), std::ios::binary) << bytes;
    }
    EXPECT_NE(loadError(file("lying.nc")).find("classic header is damaged or lies (at the dimension list, byte 16)"), std::string::npos)
        << loadError(file("lying.nc"));
    const auto size = std::filesystem::file_size(file("traj.nc"));
    std::filesystem::copy_file(file("traj.nc"), file("cut.nc"));
    std::filesystem::resize_file(file("cut.nc"), size / 2);
    const std::string cut = loadError(file("cut.nc"), 3);
    EXPECT_TRUE(cut.find("cannot open as NetCDF") != std::string::npos || cut.find("cannot read") != std::string::npos ||
                cut.find("does not exist") != std::string::npos) << cut;
}

TEST_F(AmberNetcdf, LoaderThreadsLoadTimestepsSideBySide) {
    auto src = openOrThrow(file("traj.nc"));
    test::expectConcurrentLoadsAgree(*src, 4, "q");
}

} // namespace
} // namespace glyphcast
