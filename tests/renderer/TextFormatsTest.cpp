#include "renderer/data/ParticleSource.h"
#include "tests/renderer/LoaderTestUtil.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

namespace glyphcast {
namespace {

using test::loadError;
using test::loadSet;

TEST(Xyz, PlainFramesAndElements) {
    test::TempDir dir;
    const std::string path = dir.write("w.xyz", "3\nwater\nO 0 0 0\nH 0.96 0 0\nH -0.24 0.93 0\n3\nstep 2\nO 1 0 0\nH 1.96 0 0\nH 0.76 0.93 0\n");
    auto src = std::get<std::unique_ptr<data::ParticleSource>>(data::openSource(path));
    EXPECT_EQ(src->format(), "xyz");
    ASSERT_EQ(src->frameCount(), 2u);
    const data::ParticleSet s = std::get<data::ParticleSet>(data::loadFrame(*src, 1, {}));
    ASSERT_EQ(s.size(), 3u);
    EXPECT_EQ(s.positions[0], glm::vec3(1, 0, 0));
    ASSERT_EQ(s.types.size(), 2u);
    EXPECT_EQ(s.types[0].name, "O");
    EXPECT_FLOAT_EQ(s.types[1].radius, 1.20f);
    EXPECT_EQ(s.typeOf(2), 1u);
}

TEST(Xyz, ExtendedPropertiesAndLattice) {
    test::TempDir dir;
    const std::string path = dir.write("e.extxyz",
                                       "2\nLattice=\"5 0 0 0 5 0 0 0 5\" Properties=species:S:1:pos:R:3:radius:R:1:energy:R:1 pbc=\"T T T\"\n"
                                       "Cu 0 0 0 1.3 -1.0\nAu 2.5 2.5 0 1.6 -2.0\n");
    auto src = std::get<std::unique_ptr<data::ParticleSource>>(data::openSource(path));
    EXPECT_EQ(src->attributeNames(), (std::vector<std::string>{"energy"}));
    data::LoadOptions o;
    o.colourBy = "energy";
    const data::ParticleSet s = std::get<data::ParticleSet>(data::loadFrame(*src, 0, o));
    EXPECT_EQ(s.positions[1], glm::vec3(2.5f, 2.5f, 0));
    EXPECT_EQ(s.radii, (data::ParticleArray<float>{1.3f, 1.6f}));
    ASSERT_TRUE(s.attribute);
    EXPECT_FLOAT_EQ(s.attribute->min, -2.0f);
    EXPECT_EQ(s.types[1].name, "Au");
}

TEST(Xyz, BadFiles) {
    test::TempDir dir;
    struct Case {
        std::string text;
        const char* error;
    };
    for (const Case& c : {Case{"3\nc\nH 0.0 0.0 0.0\nH 1.0 0.0 0.0\n", "line 4: file ends inside a frame of 3 atoms"},
                          Case{"3\nc\nH 0 0 0\nH 1 0 0\n", "line 1: frame claims 3 atoms but the rest of the file (18 bytes)"},
                          Case{"2000000000\nc\nH 0 0 0\n", "line 1: frame claims 2000000000 atoms"},
                          Case{"2\nc\nH 0 0 0\nH 1 x 0\n", "line 4: cannot parse \"x\" as a coordinate"},
                          Case{"2\nc\nH 0 0 0\nH 1.000\n", "line 4: expected 4 columns, found 2"},
                          Case{"1\nProperties=species:S:1:pos:R\nH 0 0 0\n", "line 2: malformed Properties"},
                          Case{"1\nProperties=species:S:1:vel:R:3\nH 0 0 0\n", "has no pos:R:3 column"}}) {
        const std::string msg = loadError(dir.write("bad.xyz", c.text));
        EXPECT_NE(msg.find(c.error), std::string::npos) << "got: " << msg;
    }
    const std::string nan = dir.write("nan.xyz", "4\nc\nH 0 0 0\nH nan 0 0\nH 1 inf 0\nH 1e39 0 0\n");
    EXPECT_EQ(loadSet(nan).size(), 1u);
    EXPECT_EQ(loadSet(nan).skippedNonFinite, 3u) << "1e39 is past float's range: skipped like inf";
}

// A small water box in GROMACS's default %8.3f format and in a high-precision %12.7f one.
std::string groFrame(const char* title, float dx, bool precise) {
    char buf[512];
    std::string s = std::string(title) + "\n    3\n";
    const char* fmt = precise ? "%5d%-5s%5s%5d%12.7f%12.7f%12.7f\n" : "%5d%-5s%5s%5d%8.3f%8.3f%8.3f%8.4f%8.4f%8.4f\n";
    std::snprintf(buf, sizeof buf, fmt, 1, "SOL", "OW", 1, 0.126 + dx, 1.624, 1.679, 0.1, 0.2, 0.3);
    s += buf;
    std::snprintf(buf, sizeof buf, fmt, 1, "SOL", "HW1", 2, 0.190 + dx, 1.661, 1.747, 0.1, 0.2, 0.3);
    s += buf;
    std::snprintf(buf, sizeof buf, fmt, 2, "NA", "NA", 3, 0.177 + dx, 1.568, 1.613, 0.1, 0.2, 0.3);
    s += buf;
    return s + "   1.86206   1.86206   1.86206\n";
}

TEST(TextFormats, AtMost256DistinctElementNames) {
    // A type id is a byte: the 257th name is an error, in each format that names its types.
    test::TempDir dir;
    auto names = [](int n, const std::string& line) {
        std::string s;
        for (int i = 0; i < n; ++i) s += "X" + std::to_string(i) + line;
        return s;
    };
    const std::string lammpsHead = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n257\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS element x y z\n";
    EXPECT_NE(loadError(dir.write("many.lammpstrj", lammpsHead + names(257, " 0 0 0\n"))).find("more than 256 distinct elements"), std::string::npos);
    EXPECT_NE(loadError(dir.write("many.xyz", "257\nc\n" + names(257, " 0 0 0\n"))).find("more than 256 distinct element names"), std::string::npos);
    EXPECT_EQ(loadError(dir.write("enough.xyz", "256\nc\n" + names(256, " 0 0 0\n"))), "no error");
}

TEST(Gro, EveryCoreParsesARunOfTheAtomsAndTheSetIsTheOneOfOnePass) {
    // 200k atoms (~9 MB: several runs), an element first seen half way, NaN coordinates in
    // several runs, then a second frame.
    test::TempDir dir;
    const int n = 200000;
    std::string text = "big box\n" + std::to_string(n) + "\n";
    const char* names[] = {"OW", "HW1", "NA", "CL"};
    char line[128];
    for (int i = 0; i < n; ++i) {
        const char* atom = i < n / 2 ? names[i % 2] : names[i % 4];
        std::snprintf(line, sizeof line, "%5d%-5s%5s%5d%8.3f%8.3f%8.3f\n", i % 99999 + 1, "SOL", atom, i % 99999 + 1, 0.001 * (i % 9973), 0.002 * (i % 7919), 1.5);
        text += line;
        if (i % 49999 == 7) text.replace(text.size() - 9, 8, "     nan");
    }
    text += "   9.97300  15.83800   3.00000\n";
    text += groFrame("second", 0.5f, false);
    const std::string path = dir.write("big.gro", text);
    const data::ParticleSet a = test::expectParallelEqualsOnePass(path, "");
    EXPECT_EQ(a.size(), static_cast<std::size_t>(n - 4));
    EXPECT_EQ(a.skippedNonFinite, 4u);
    ASSERT_EQ(a.types.size(), 4u);
    EXPECT_EQ(a.types[2].name, "Na") << "types numbered in order of first appearance, as one pass would";
    EXPECT_NEAR(test::loadSet(path, 1).positions[0].x, 0.626f, 1e-4) << "the next frame after the parallel one";
    ASSERT_TRUE(a.cell) << "the box line, for the outline";
    EXPECT_EQ(a.cell->edges[0], glm::dvec3(9.973, 0, 0));
    EXPECT_EQ(a.cell->edges[1], glm::dvec3(0, 15.838, 0));
    EXPECT_EQ(a.cell->edges[2], glm::dvec3(0, 0, 3.0));
}

TEST(Xyz, EveryCoreParsesARunOfTheAtomsAndTheSetIsTheOneOfOnePass) {
    // 200k atoms (~7 MB: several runs) far from (0, 0, 0), species first seen half way, a NaN
    // first atom (the origin is the first kept one's) and NaNs in later runs, a colour column.
    test::TempDir dir;
    const int n = 200000;
    std::string text = std::to_string(n) + "\nProperties=species:S:1:pos:R:3:charge:R:1\n";
    const char* species[] = {"Cu", "Zr", "Al", "O"};
    for (int i = 0; i < n; ++i) {
        const char* e = i < n / 2 ? species[i % 2] : species[i % 4];
        const std::string x = i % 49999 == 0 ? "nan" : std::to_string(5000.0 + 0.001 * (i % 9973));
        text += std::string(e) + " " + x + " " + std::to_string(0.002 * (i % 7919)) + " 1.5 " + std::to_string(-0.25 * i) + "\n";
    }
    const std::string path = dir.write("big.xyz", text);
    const data::ParticleSet a = test::expectParallelEqualsOnePass(path, "charge");
    EXPECT_EQ(a.size(), static_cast<std::size_t>(n - 5)) << "the 5 nan atoms are skipped";
    EXPECT_EQ(a.origin.x, 5000.0) << "the first kept atom's rounded position";
    EXPECT_EQ(a.types.size(), 4u);
}

TEST(TextFormats, KeysArePlacesInTheFileCountingTheSkippedAtoms) {
    // What a pick reports for a file without ids: the atom's place in its frame (0-based), the
    // same whether atoms before it were skipped as non-finite or not.
    test::TempDir dir;
    data::LoadOptions keyed;
    keyed.keepKeys = true;
    const data::ParticleSet x = loadSet(dir.write("k.xyz", "5\nc\nH 0 0 0\nH nan 0 0\nO 1 0 0\nH 1 inf 0\nC 2 0 0\n"), 0, keyed);
    EXPECT_EQ(x.keys, (data::ParticleArray<std::uint32_t>{0, 2, 4}));
    EXPECT_FALSE(x.keysAreIds);
    std::string gro = "t\n    3\n";
    char line[96];
    for (int i = 0; i < 3; ++i) {
        std::snprintf(line, sizeof line, "%5d%-5s%5s%5d%8.3f%8.3f%8.3f\n", 1, "SOL", "OW", i + 1, 0.1 * i, 0.2, 0.3);
        gro += line;
        if (i == 0) gro.replace(gro.size() - 9, 8, "     nan");
    }
    const data::ParticleSet g = loadSet(dir.write("k.gro", gro + "   1.0   1.0   1.0\n"), 0, keyed);
    EXPECT_EQ(g.keys, (data::ParticleArray<std::uint32_t>{1, 2}));
    const std::string pdb = "REMARK x\n"
                            "ATOM      1  O   HOH A   1         nan   2.000   3.000  1.00  0.00           O\n"
                            "ATOM      2  H1  HOH A   1       4.000   5.000   6.000  1.00  0.00           H\n"
                            "TER\n"
                            "HETATM    3  H2  HOH A   1       7.000   8.000   9.000  1.00  0.00           H\n";
    const data::ParticleSet p = loadSet(dir.write("k.pdb", pdb), 0, keyed);
    EXPECT_EQ(p.keys, (data::ParticleArray<std::uint32_t>{1, 2}));
    EXPECT_TRUE(loadSet(dir.write("k2.xyz", "1\nc\nH 0 0 0\n")).keys.empty()) << "kept only when asked";
}

TEST(Xyz, AFrameOfNoAtomsIsAnEmptySet) {
    // Found by fuzz-loaders: the parallel parse had no run to give the calling thread.
    test::TempDir dir;
    const std::string path = dir.write("none.xyz", "0\nempty\n2\nnext\nH 0 0 0\nH 1 0 0\n");
    EXPECT_EQ(loadSet(path, 0).size(), 0u);
    EXPECT_EQ(loadSet(path, 1).size(), 2u);
}

TEST(Gro, FixedColumnsPrecisionAndFrames) {
    test::TempDir dir;
    const std::string path = dir.write("w.gro", groFrame("Water t= 0.0", 0, false) + groFrame("Water t= 1.0", 0.5f, false));
    auto src = std::get<std::unique_ptr<data::ParticleSource>>(data::openSource(path));
    EXPECT_EQ(src->format(), "gro");
    ASSERT_EQ(src->frameCount(), 2u);
    const data::ParticleSet s = std::get<data::ParticleSet>(data::loadFrame(*src, 1, {}));
    ASSERT_EQ(s.size(), 3u);
    EXPECT_NEAR(s.positions[0].x, 0.626f, 1e-6);
    ASSERT_EQ(s.types.size(), 3u);
    EXPECT_EQ(s.types[0].name, "O");
    EXPECT_EQ(s.types[1].name, "H");
    EXPECT_EQ(s.types[2].name, "Na");
    EXPECT_NEAR(s.types[0].radius, 0.152f, 1e-6);  // nm
    const data::ParticleSet p = loadSet(dir.write("p.gro", groFrame("precise", 0, true)));
    EXPECT_NEAR(p.positions[2].z, 1.613f, 1e-6);
}

TEST(Gro, BadFiles) {
    test::TempDir dir;
    std::string truncated = groFrame("t", 0, false);
    truncated.resize(truncated.find("HW1") + 10);
    EXPECT_NE(loadError(dir.write("a.gro", truncated)).find("line 2: frame claims 3 atoms but the rest of the file"), std::string::npos);
    std::string missingAtom = groFrame("t", 0, false);
    missingAtom.erase(missingAtom.find("    2NA"), missingAtom.find("   1.86206") - missingAtom.find("    2NA"));
    const std::string m = loadError(dir.write("m.gro", missingAtom));
    EXPECT_NE(m.find("file ends where the box line was expected"), std::string::npos) << m;
    EXPECT_NE(loadError(dir.write("b.gro", "t\nmany\n")).find("line 2: the second line of a frame must be the atom count"), std::string::npos);
    std::string garbled = groFrame("t", 0, false);
    garbled.replace(garbled.find("1.624"), 5, "1.6x4");
    const std::string msg = loadError(dir.write("c.gro", garbled));
    EXPECT_NE(msg.find("line 3: cannot parse \"1.6x4\""), std::string::npos) << msg;
}

TEST(Pdb, AtomsHetatmsModelsAndElements) {
    test::TempDir dir;
    const std::string atoms =
        "ATOM      1  N   ALA A   1      11.104   6.134  -6.504  1.00  0.00           N\n"
        "ATOM      2  CA  ALA A   1      11.639   6.071  -5.147  1.00 12.50           C\n"
        "HETATM    3 FE   HEM A   2       1.000   2.000   3.000  0.50 40.00          FE\n"
        "ATOM      4 1HB  ALA A   1      12.000   7.000  -4.000  1.00  0.00\n";
    const std::string path = dir.write("p.pdb", "HEADER    TEST\nCRYST1    1.000\nMODEL        1\n" + atoms + "ENDMDL\nMODEL        2\n" + atoms + "ENDMDL\nEND\n");
    auto src = std::get<std::unique_ptr<data::ParticleSource>>(data::openSource(path));
    EXPECT_EQ(src->format(), "pdb");
    ASSERT_EQ(src->frameCount(), 2u);
    data::LoadOptions o;
    o.colourBy = "bfactor";
    const data::ParticleSet s = std::get<data::ParticleSet>(data::loadFrame(*src, 1, o));
    ASSERT_EQ(s.size(), 4u);
    EXPECT_EQ(s.positions[2], glm::vec3(1, 2, 3));
    std::vector<std::string> names;
    for (const auto& t : s.types) names.push_back(t.name);
    EXPECT_EQ(names, (std::vector<std::string>{"N", "C", "Fe", "H"}));
    EXPECT_FLOAT_EQ(s.types[2].radius, 2.04f);
    ASSERT_TRUE(s.attribute);
    EXPECT_FLOAT_EQ(s.attribute->max, 40.0f);
    // No MODEL records: the whole file is one frame.
    EXPECT_EQ(loadSet(dir.write("q.pdb", atoms)).size(), 4u);
}

TEST(Pdb, BadFiles) {
    test::TempDir dir;
    EXPECT_NE(loadError(dir.write("a.pdb", "ATOM      1  N   ALA A   1      11.104   6.134\n")).find("line 1: ATOM record is 46 characters"), std::string::npos);
    EXPECT_NE(loadError(dir.write("b.pdb", "ATOM      1  N   ALA A   1      11.104   abcde  -6.504  1.00  0.00           N\n")).find("line 1: cannot parse \"abcde\""), std::string::npos);
    EXPECT_NE(loadError(dir.write("c.pdb", "HEADER    NOTHING\nEND\n")).find("no ATOM or HETATM records"), std::string::npos);
}

TEST(Detect, ContentBeatsExtensionAndUnknownIsAnError) {
    test::TempDir dir;
    const std::string lammps = dir.write("looks.xyz", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id x y z\n1 0.5 0.5 0.5\n");
    EXPECT_EQ(std::get<std::unique_ptr<data::ParticleSource>>(data::openSource(lammps))->format(), "lammps");
    const std::string xyz = dir.write("looks.pdb", "1\ncomment\nC 0 0 0\n");
    EXPECT_EQ(std::get<std::unique_ptr<data::ParticleSource>>(data::openSource(xyz))->format(), "xyz");
    const std::string gro = dir.write("noext", groFrame("Water", 0, false));
    EXPECT_EQ(std::get<std::unique_ptr<data::ParticleSource>>(data::openSource(gro))->format(), "gro");
    EXPECT_NE(loadError(dir.write("junk.bin", "\x01\x02 hello")).find("unrecognised format"), std::string::npos);
    EXPECT_NE(loadError(dir.file("missing.xyz")).find("no such file or data set"), std::string::npos);
    EXPECT_NE(loadError(xyz + "?format=tiff").find("unknown format \"tiff\""), std::string::npos);
    EXPECT_EQ(loadSet(xyz + "?format=xyz&radius=0.25").types[0].radius, 0.25f);
}

TEST(Detect, DataSpecParsing) {
    const data::DataSpec s = data::parseDataSpec("synthetic:crack?n=5&seed=2&flag");
    EXPECT_EQ(s.location, "synthetic:crack");
    EXPECT_EQ(s.params.at("n"), "5");
    EXPECT_EQ(s.params.at("seed"), "2");
    EXPECT_EQ(s.params.at("flag"), "");
}

} // namespace
} // namespace glyphcast
