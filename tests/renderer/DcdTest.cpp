// DCD trajectories, written here by a small writer that follows the CHARMM/NAMD layout (Fortran
// unformatted records: the 84-byte CORD header with its 20 control words, the title, the atom
// count, then per frame an optional unit cell of 6 doubles and X, Y, Z as float32), in both
// byte orders and both record marker sizes; typed by a PDB topology; followed while written.
#include "renderer/data/ParticleSource.h"
#include "tests/renderer/LoaderTestUtil.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>

namespace glyphcast {
namespace {

using test::loadError;
using test::loadSet;

struct DcdOptions {
    bool bigEndian = false;
    bool marker8 = false;
    bool cell = true;
    std::int32_t istart = 100, nsavc = 10;
};

class DcdWriter {
public:
    explicit DcdWriter(DcdOptions o) : o_(o) {}

    std::string header(std::uint32_t atoms, std::int32_t frames) const {
        std::string head = "CORD";
        std::int32_t icntrl[20] = {};
        icntrl[0] = frames, icntrl[1] = o_.istart, icntrl[2] = o_.nsavc, icntrl[3] = frames * o_.nsavc;
        icntrl[10] = o_.cell ? 1 : 0;
        icntrl[19] = 24;  // CHARMM version: the CHARMM layout (float DELTA, cell flag)
        for (std::int32_t v : icntrl) head += word(static_cast<std::uint32_t>(v));
        std::string title = word(1) + std::string(80, ' ');
        std::memcpy(title.data() + 4, "written by glyphcast's DcdTest", 30);
        return record(head) + record(title) + record(word(atoms));
    }

    std::string frame(const std::vector<glm::vec3>& p, glm::dvec3 box = glm::dvec3(20.0)) const {
        std::string out;
        if (o_.cell) {
            const double cell[6] = {box.x, 90.0, box.y, 90.0, 90.0, box.z};
            std::string c;
            for (double v : cell) {
                std::uint64_t bits;
                std::memcpy(&bits, &v, 8);
                c += o_.bigEndian ? be64(bits) : std::string(reinterpret_cast<const char*>(&bits), 8);
            }
            out += record(c);
        }
        for (int axis = 0; axis < 3; ++axis) {
            std::string a;
            for (const glm::vec3& q : p) {
                std::uint32_t bits;
                std::memcpy(&bits, &q[axis], 4);
                a += word(bits);
            }
            out += record(a);
        }
        return out;
    }

private:
    std::string word(std::uint32_t v) const {
        if (o_.bigEndian) v = __builtin_bswap32(v);
        return std::string(reinterpret_cast<const char*>(&v), 4);
    }
    static std::string be64(std::uint64_t v) {
        v = __builtin_bswap64(v);
        return std::string(reinterpret_cast<const char*>(&v), 8);
    }
    std::string marker(std::size_t n) const {
        if (!o_.marker8) return word(static_cast<std::uint32_t>(n));
        std::uint64_t v = n;
        return o_.bigEndian ? be64(v) : std::string(reinterpret_cast<const char*>(&v), 8);
    }
    std::string record(const std::string& payload) const { return marker(payload.size()) + payload + marker(payload.size()); }
    DcdOptions o_;
};

std::vector<std::vector<glm::vec3>> trajectory(int frames, int atoms) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 20.0f);
    std::vector<std::vector<glm::vec3>> t(static_cast<std::size_t>(frames));
    for (auto& f : t)
        for (int i = 0; i < atoms; ++i) f.emplace_back(u(rng), u(rng), u(rng));
    return t;
}

// The same positions as a LAMMPS text dump printing 6 significant digits, as `dump custom`
// does by default.
std::string asLammps(const std::vector<std::vector<glm::vec3>>& t) {
    std::string out;
    char line[160];
    for (std::size_t f = 0; f < t.size(); ++f) {
        out += "ITEM: TIMESTEP\n" + std::to_string(100 + 10 * f) + "\nITEM: NUMBER OF ATOMS\n" + std::to_string(t[f].size()) +
               "\nITEM: BOX BOUNDS pp pp pp\n0 20\n0 20\n0 20\nITEM: ATOMS id type x y z\n";
        for (std::size_t i = 0; i < t[f].size(); ++i) {
            std::snprintf(line, sizeof line, "%zu 1 %g %g %g\n", i + 1, t[f][i].x, t[f][i].y, t[f][i].z);
            out += line;
        }
    }
    return out;
}

std::string dcdOf(const std::vector<std::vector<glm::vec3>>& t, DcdOptions o = {}) {
    DcdWriter w(o);
    std::string s = w.header(static_cast<std::uint32_t>(t.front().size()), static_cast<std::int32_t>(t.size()));
    for (const auto& f : t) s += w.frame(f);
    return s;
}

TEST(Dcd, EveryLayoutReadsThePositionsTheTextDumpPrints) {
    const auto t = trajectory(3, 500);
    test::TempDir dir;
    auto text = test::openOrThrow(dir.write("same.lammpstrj", asLammps(t)));
    for (DcdOptions o : {DcdOptions{}, DcdOptions{true, false, true}, DcdOptions{false, true, false}, DcdOptions{true, true, false}}) {
        const std::string path = dir.write("t.bin", dcdOf(t, o));  // no extension: recognised by content
        auto dcd = test::openOrThrow(path);
        EXPECT_EQ(dcd->format(), "dcd");
        ASSERT_EQ(dcd->frameCount(), 3u);
        for (std::size_t f = 0; f < 3; ++f) {
            EXPECT_EQ(dcd->frameLabel(f).step, 100 + 10 * f);
            data::LoadOptions keys;
            keys.keepKeys = true;
            const data::ParticleSet a = std::get<data::ParticleSet>(data::loadFrame(*dcd, f, keys));
            const data::ParticleSet b = std::get<data::ParticleSet>(data::loadFrame(*text, f, {}));
            ASSERT_EQ(a.size(), b.size());
            double worst = 0;
            for (std::size_t i = 0; i < a.size(); ++i) {
                EXPECT_EQ(a.positions[i], t[f][i]) << "the DCD's floats exactly";
                worst = std::max(worst, static_cast<double>(glm::length(a.positions[i] - b.positions[i]) / std::max(1.0f, glm::length(b.positions[i]))));
            }
            EXPECT_LT(worst, 1e-5) << "within the text's 6 printed digits";
            EXPECT_EQ(a.keys[42], 42u) << "keys are the atoms' places: the culling stays warm across frames";
        }
    }
    // Without a topology: one type, the touching radius of the cell's density.
    const data::ParticleSet s = loadSet(dir.file("t.bin"));
    EXPECT_EQ(s.types.size(), 1u);
    EXPECT_GT(s.types[0].radius, 0.5f * 0.56f * std::cbrt(8000.0f / 500.0f));
    EXPECT_LT(s.types[0].radius, 1.5f * 0.56f * std::cbrt(8000.0f / 500.0f));
}

TEST(Dcd, ATopologyBesideItGivesTheTypes) {
    std::vector<std::vector<glm::vec3>> t = {{{1, 2, 3}, {4, 5, 6}, {7, 8, 9}}};
    test::TempDir dir;
    const std::string pdb =
        "ATOM      1  O   HOH A   1       1.000   2.000   3.000  1.00  0.00           O\n"
        "ATOM      2  H1  HOH A   1       4.000   5.000   6.000  1.00  0.00           H\n"
        "ATOM      3  H2  HOH A   1       7.000   8.000   9.000  1.00  0.00           H\n";
    dir.write("sys.pdb", pdb);
    const std::string traj = dir.write("traj.dcd", dcdOf(t));
    const data::ParticleSet s = loadSet(traj + "?topology=sys.pdb");
    ASSERT_EQ(s.size(), 3u);
    ASSERT_EQ(s.types.size(), 2u);
    EXPECT_EQ(s.types[s.typeOf(0)].name, "O");
    EXPECT_EQ(s.types[s.typeOf(1)].name, "H");
    EXPECT_EQ(s.typeOf(1), s.typeOf(2));
    EXPECT_NEAR(s.types[s.typeOf(0)].radius, 1.52f, 1e-3) << "oxygen's vdW radius from the PDB's element";
    // A topology of other atoms, or one on a format that has its own types, is refused.
    dir.write("two.pdb", pdb.substr(0, pdb.rfind("ATOM")));
    EXPECT_NE(loadError(traj + "?topology=two.pdb").find("the topology " + dir.file("two.pdb") + " has 2 atoms, the DCD 3"), std::string::npos)
        << loadError(traj + "?topology=two.pdb");
    EXPECT_NE(loadError(traj + "?topology=missing.pdb").find("topology: "), std::string::npos);
    EXPECT_NE(loadError(dir.file("sys.pdb") + "?topology=sys.pdb").find("topology= types a DCD"), std::string::npos);
    EXPECT_NE(loadError(traj + "?group=all").find("group= names an H5MD particle group; this is a dcd file"), std::string::npos);
}

TEST(Dcd, AFileStillBeingWrittenGainsItsCompleteFrames) {
    const auto t = trajectory(4, 200);
    DcdWriter w({});
    test::TempDir dir;
    const std::string path = dir.file("run.dcd");
    const std::string head = w.header(200, 0) + w.frame(t[0]);  // NAMD fills in the count late
    { std::ofstream(path, std::ios::binary) << head; }
    auto src = test::openOrThrow(path);
    EXPECT_TRUE(src->followable());
    EXPECT_EQ(src->frameCount(), 1u);
    const std::string second = w.frame(t[1]);
    { std::ofstream(path, std::ios::binary | std::ios::app) << second << w.frame(t[2]).substr(0, 700); }
    EXPECT_EQ(src->refresh(), 1u) << "the half-written third frame waits";
    EXPECT_EQ(std::get<data::ParticleSet>(data::loadFrame(*src, 1, {})).positions[7], t[1][7]);
    {
        std::ofstream(path, std::ios::binary | std::ios::app) << w.frame(t[2]).substr(700);
        // The writer updates the header's frame count as it goes (NAMD does): not a rewrite.
        std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
        const std::string updated = w.header(200, 3);
        f.write(updated.data(), static_cast<std::streamsize>(updated.size()));
    }
    EXPECT_EQ(src->refresh(), 1u);
    EXPECT_EQ(std::get<data::ParticleSet>(data::loadFrame(*src, 2, {})).positions[199], t[2][199]);
    // A small one: the header lies inside the last 4 KiB read, and its count changes.
    const auto few = trajectory(2, 10);
    const std::string small = dir.file("small.dcd");
    { std::ofstream(small, std::ios::binary) << w.header(10, 1) << w.frame(few[0]); }
    auto s = test::openOrThrow(small);
    {
        std::ofstream(small, std::ios::binary | std::ios::app) << w.frame(few[1]);
        std::fstream f(small, std::ios::binary | std::ios::in | std::ios::out);
        const std::string updated = w.header(10, 2);
        f.write(updated.data(), static_cast<std::streamsize>(updated.size()));
    }
    EXPECT_EQ(s->refresh(), 1u) << "a header updated by its writer is no rewrite";
    // Cut below what was read: an error for the data set, kept.
    std::filesystem::resize_file(path, head.size() + 100);
    EXPECT_THROW(src->refresh(), data::DataError);
    EXPECT_TRUE(std::holds_alternative<data::DataError>(data::loadFrame(*src, 0, {})));
}

TEST(Dcd, BadFilesSayWhatIsWrong) {
    const auto t = trajectory(1, 10);
    const std::string good = dcdOf(t);
    test::TempDir dir;
    struct Case {
        std::string bytes;
        const char* error;
    };
    std::string veld = good;
    std::memcpy(veld.data() + 4, "VELD", 4);
    std::string badEnd = good;
    badEnd[4 + 84] = 83;  // the header's end marker
    std::string fixed = good;
    const std::int32_t namnf = 3;
    std::memcpy(fixed.data() + 8 + 4 * 8, &namnf, 4);
    std::string zeroAtoms = good;
    const std::size_t natom = 4 + 84 + 4 + 4 + 84 + 4 + 4;
    std::memset(zeroAtoms.data() + natom, 0, 4);
    for (const Case& c : {Case{good.substr(0, 50), "file ends inside the header"}, Case{veld, "a velocity DCD"},
                          Case{badEnd, "the header record's end marker does not match"}, Case{fixed, "fixed atoms (NAMNF = 3)"},
                          Case{zeroAtoms, "atom count 0"}, Case{good.substr(0, good.size() - 5), "no complete frame after the header"}}) {
        const std::string msg = loadError(dir.write("bad.dcd", c.bytes));
        EXPECT_NE(msg.find(c.error), std::string::npos) << "got: " << msg;
    }
    // A frame whose X record lies about its length.
    std::string lying = good;
    const std::size_t x = natom + 4 + 4 + (4 + 48 + 4);
    const std::uint32_t wrong = 12;
    std::memcpy(lying.data() + x, &wrong, 4);
    EXPECT_NE(loadError(dir.write("lying.dcd", lying)).find("X record is 12 bytes, expected 40"), std::string::npos) << loadError(dir.file("lying.dcd"));
    EXPECT_NE(loadError(dir.write("c.dcd", good) + "?colour=vx").find("a DCD holds positions only"), std::string::npos);
}

} // namespace
} // namespace glyphcast
