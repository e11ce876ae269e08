#include "renderer/data/ParticleSource.h"
#include "tests/renderer/LoaderTestUtil.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <fstream>

#include <filesystem>

namespace glyphcast {
namespace {

using test::loadError;
using test::loadSet;

std::string header(std::uint64_t step, std::uint64_t atoms, const std::string& box, const std::string& columns) {
    return "ITEM: TIMESTEP\n" + std::to_string(step) + "\nITEM: NUMBER OF ATOMS\n" + std::to_string(atoms) + "\n" + box + "ITEM: ATOMS " + columns + "\n";
}
const std::string kBox = "ITEM: BOX BOUNDS pp pp pp\n0 10\n0 20\n0 30\n";

TEST(Lammps, AnyColumnOrderAndTypes) {
    test::TempDir dir;
    const std::string path = dir.write("a.dump", header(0, 3, kBox, "z id y type x") + "3 1 2 1 1\n6 2 5 2 4\n9 3 8 2 7\n");
    const data::ParticleSet s = loadSet(path);
    ASSERT_EQ(s.size(), 3u);
    EXPECT_EQ(s.positions[1], glm::vec3(4, 5, 6));
    ASSERT_EQ(s.types.size(), 2u);
    EXPECT_EQ(s.typeOf(0), 0u);
    EXPECT_EQ(s.typeOf(2), 1u);
    EXPECT_EQ(s.types[1].name, "type 2");
    // Default radius: 0.56 (V/N)^(1/3) of the first box.
    EXPECT_NEAR(s.types[0].radius, 0.56 * std::cbrt(6000.0 / 3.0), 1e-4);
}

TEST(Lammps, ScaledUnwrappedAndTriclinic) {
    test::TempDir dir;
    const std::string scaled = dir.write("s.dump", header(0, 1, kBox, "id xs ys zs") + "1 0.5 0.25 0.1\n");
    EXPECT_EQ(loadSet(scaled).positions[0], glm::vec3(5, 5, 3));
    const std::string unwrapped = dir.write("u.dump", header(0, 1, kBox, "id xu yu zu") + "1 -3 25 31\n");
    EXPECT_EQ(loadSet(unwrapped).positions[0], glm::vec3(-3, 25, 31));
    // Tilted cell: xlo 0, lx 10, xy 2, xz 1, yz 3; bounds are of the tilted box.
    const std::string tri = "ITEM: BOX BOUNDS xy xz yz pp pp pp\n0 13 2\n0 23 1\n0 30 3\n";
    const std::string triPath = dir.write("t.dump", header(0, 1, tri, "id type xs ys zs") + "1 1 0.5 0.5 0.5\n");
    const data::ParticleSet triSet = loadSet(triPath);
    const glm::vec3 p = triSet.positions[0];
    ASSERT_TRUE(triSet.cell) << "the simulation cell, for the outline";
    EXPECT_EQ(triSet.cell->corner, glm::dvec3(0, 0, 0));
    EXPECT_EQ(triSet.cell->edges[0], glm::dvec3(10, 0, 0));
    EXPECT_EQ(triSet.cell->edges[1], glm::dvec3(2, 20, 0));
    EXPECT_EQ(triSet.cell->edges[2], glm::dvec3(1, 3, 30));
    // x = xlo + xs lx + ys xy + zs xz = 0 + 5 + 1 + 0.5; y = ylo + ys ly + zs yz = 10 + 1.5; z = 15
    EXPECT_NEAR(p.x, 6.5f, 1e-5);
    EXPECT_NEAR(p.y, 11.5f, 1e-5);
    EXPECT_NEAR(p.z, 15.0f, 1e-5);
}

TEST(Lammps, TimestepsAreIndexedAndLoadOnDemand) {
    test::TempDir dir;
    std::string text;
    for (int t = 0; t < 4; ++t) {
        text += "ITEM: TIME\n" + std::to_string(t * 0.5) + "\n" + header(static_cast<std::uint64_t>(t * 100), static_cast<std::uint64_t>(t + 1), kBox, "id type x y z");
        for (int a = 0; a <= t; ++a) text += std::to_string(a + 1) + " 1 " + std::to_string(t) + " 0 " + std::to_string(a) + "\n";
    }
    const std::string path = dir.write("multi.lammpstrj", text);
    auto src = std::get<std::unique_ptr<data::ParticleSource>>(data::openSource(path));
    EXPECT_EQ(src->format(), "lammps");
    ASSERT_EQ(src->frameCount(), 4u);
    const data::ParticleSet s = std::get<data::ParticleSet>(data::loadFrame(*src, 2, {}));
    ASSERT_EQ(s.size(), 3u);
    EXPECT_EQ(s.positions[2], glm::vec3(2, 0, 2));
}

TEST(Lammps, ExtraColumnsAsAttributesAndRadiusColumns) {
    test::TempDir dir;
    const std::string path = dir.write("c.dump", header(0, 3, kBox, "id type x y z c_pe radius") + "1 1 0 0 0 -3.5 0.5\n2 1 1 0 0 -1.5 0.7\n3 2 2 0 0 -2.0 0.9\n");
    auto src = std::get<std::unique_ptr<data::ParticleSource>>(data::openSource(path));
    EXPECT_EQ(src->attributeNames(), (std::vector<std::string>{"id", "c_pe"}));
    data::LoadOptions o;
    o.colourBy = "c_pe";
    const data::ParticleSet s = std::get<data::ParticleSet>(data::loadFrame(*src, 0, o));
    ASSERT_TRUE(s.attribute);
    EXPECT_EQ(s.attribute->values, (data::ParticleArray<float>{-3.5f, -1.5f, -2.0f}));
    EXPECT_FLOAT_EQ(s.attribute->min, -3.5f);
    EXPECT_FLOAT_EQ(s.attribute->max, -1.5f);
    ASSERT_EQ(s.radii.size(), 3u);
    EXPECT_FLOAT_EQ(s.radii[2], 0.9f);
    EXPECT_FLOAT_EQ(s.types[0].radius, 0.6f);
    EXPECT_DOUBLE_EQ(s.bytesPerParticle(), 12.0 + 1.0 + 4.0 + 4.0);
    // Not asked for: neither attribute nor radii are held.
    data::LoadOptions lean;
    lean.perParticleRadius = false;
    const data::ParticleSet l = std::get<data::ParticleSet>(data::loadFrame(*src, 0, lean));
    EXPECT_FALSE(l.attribute);
    EXPECT_TRUE(l.radii.empty());
    EXPECT_DOUBLE_EQ(l.bytesPerParticle(), 13.0);
    EXPECT_FLOAT_EQ(l.types[0].radius, 0.6f);  // the mean of its radii, though they are not held
    o.colourBy = "c_ke";
    auto bad = data::loadFrame(*src, 0, o);
    ASSERT_TRUE(std::holds_alternative<data::DataError>(bad));
    EXPECT_NE(std::string(std::get<data::DataError>(bad).what()).find("cannot colour by \"c_ke\""), std::string::npos);
    const std::string d = dir.write("d.dump", header(0, 1, kBox, "id type x y z diameter") + "1 1 0 0 0 3\n");
    EXPECT_FLOAT_EQ(loadSet(d).radii[0], 1.5f);
}

TEST(Lammps, ElementColumnNamesTypes) {
    test::TempDir dir;
    const std::string path = dir.write("e.dump", header(0, 3, kBox, "id element x y z") + "1 Cu 0 0 0\n2 O 1 0 0\n3 Cu 2 0 0\n");
    const data::ParticleSet s = loadSet(path);
    ASSERT_EQ(s.types.size(), 2u);
    EXPECT_EQ(s.types[0].name, "Cu");
    EXPECT_FLOAT_EQ(s.types[0].radius, 1.40f);
    EXPECT_FLOAT_EQ(s.types[1].radius, 1.52f);
    EXPECT_EQ(s.typeOf(2), 0u);
}

TEST(Lammps, NonFiniteAtomsAreSkippedAndCounted) {
    test::TempDir dir;
    const std::string path = dir.write("n.dump", header(0, 6, kBox, "id type x y z") + "1 1 0 0 0\n2 1 nan 0 0\n3 1 0 inf 0\n4 1 1 1 1e999\n5 1 1e39 0 0\n6 1 0 -1e150 0\n");
    const data::ParticleSet s = loadSet(path);
    EXPECT_EQ(s.size(), 1u);
    EXPECT_EQ(s.skippedNonFinite, 5u) << "past float's range counts as non-finite, without a float conversion of it";
}

TEST(Lammps, KeysAreTheIdsElseThePlacesInTheTimestep) {
    // What a pick reports: the id the file gives the atom, in any order; without an id column,
    // its place, skipped atoms counted.
    test::TempDir dir;
    data::LoadOptions keyed;
    keyed.keepKeys = true;
    const data::ParticleSet ids = loadSet(dir.write("i.dump", header(0, 3, kBox, "id type x y z") + "30 1 0 0 0\n7 1 nan 0 0\n12 1 1 1 1\n"), 0, keyed);
    EXPECT_EQ(ids.keys, (data::ParticleArray<std::uint32_t>{30, 12}));
    EXPECT_TRUE(ids.keysAreIds);
    const data::ParticleSet places = loadSet(dir.write("p.dump", header(0, 3, kBox, "type x y z") + "1 nan 0 0\n1 0 0 0\n1 1 1 1\n"), 0, keyed);
    EXPECT_EQ(places.keys, (data::ParticleArray<std::uint32_t>{1, 2}));
    EXPECT_FALSE(places.keysAreIds);
}

TEST(Lammps, BadFilesNameTheLineAndTheReason) {
    test::TempDir dir;
    struct Case {
        std::string text;
        const char* error;
    };
    const Case cases[] = {
        {header(0, 3, kBox, "id type x y z") + "1 1 0.25 0.50 0.75\n2 1 0.25 0.50 0.75\n", "line 11: file ends inside the atoms of timestep 0"},
        {header(0, 3, kBox, "id type x y z") + "1 1 0 0 0\n2 1 0 0 0\n", "line 9: NUMBER OF ATOMS is 3 but the rest of the file (20 bytes)"},
        {header(0, 999999999, kBox, "id type x y z") + "1 1 0 0 0\n", "line 9: NUMBER OF ATOMS is 999999999 but the rest of the file"},
        {header(0, 2, kBox, "id type x y z") + "1 1 0 0 0\n2 1 0 zero 0\n", "line 11: cannot parse \"zero\" as a number in column y"},
        {header(0, 1, kBox, "id type x y z") + "1 1 0.25 0.50\n", "line 10: expected 5 columns, found 4"},
        {header(0, 1, kBox, "id type vx vy vz") + "1 1 0 0 0\n", "has no position columns"},
        {header(0, 1, kBox, "id type x y z") + "1 0 0 0 0\n", "line 10: type \"0\" is not an integer from 1 to 256"},
        {"ITEM: TIMESTEP\nabc\n", "line 2: timestep is not an integer"},
        {"ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 nan\n0 1\n", "line 7: box bounds are not finite"},
        {"ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n1\nITEM: ATOMS id x y z\n1 0 0 0\n", "ITEM: ATOMS before ITEM: BOX BOUNDS"},
        {"ITEM: TIMESTEP\n0\n", "line 3: file ends where ITEM: ATOMS was expected"},
        {"ITEM: TIMESTEP\n0\nhello\n", "line 3: expected an \"ITEM:\" line"},
    };
    for (const Case& c : cases) {
        const std::string path = dir.write("bad.dump", c.text);
        const std::string msg = loadError(path);
        EXPECT_NE(msg.find(c.error), std::string::npos) << "got: " << msg;
        EXPECT_NE(msg.find("bad.dump"), std::string::npos) << msg;
    }
}

} // namespace
} // namespace glyphcast

namespace glyphcast {
namespace {

TEST(Lammps, LargeInputsReportProgressUpToTheTotal) {
    test::TempDir dir;
    std::string text = header(0, 200000, kBox, "id type x y z");
    for (int i = 0; i < 200000; ++i) text += "1 1 0.5 0.5 0.5\n";
    const std::string path = dir.write("big.dump", text);
    data::LoadOptions o;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> calls;
    o.progress = [&](std::uint64_t done, std::uint64_t total) { calls.emplace_back(done, total); };
    o.progressThresholdBytes = 1;
    EXPECT_EQ(loadSet(path, 0, o).size(), 200000u);
    ASSERT_GE(calls.size(), 2u);
    EXPECT_EQ(calls.back().first, calls.back().second);
    for (std::size_t i = 1; i < calls.size(); ++i) EXPECT_GE(calls[i].first, calls[i - 1].first);
    calls.clear();
    o.progressThresholdBytes = 1ull << 40;  // below the threshold: silent
    loadSet(path, 0, o);
    EXPECT_TRUE(calls.empty());
}

TEST(Lammps, AFileThatShrinksOrChangesAfterOpeningIsAnErrorNotACrash) {
    test::TempDir dir;
    std::string text;
    for (int step = 0; step < 3; ++step) text += header(step, 2, kBox, "id type x y z") + "1 1 1 1 1\n2 1 2 2 2\n";
    const std::string path = dir.write("grow.dump", text);
    auto opened = data::openSource(path);
    ASSERT_TRUE(std::holds_alternative<std::unique_ptr<data::ParticleSource>>(opened));
    auto& source = *std::get<std::unique_ptr<data::ParticleSource>>(opened);
    ASSERT_TRUE(std::holds_alternative<data::ParticleSet>(data::loadFrame(source, 2, {})));
    std::filesystem::resize_file(path, text.size() / 3);  // another process truncates it (reading the map past the end: SIGBUS)
    auto cut = data::loadFrame(source, 2, {});
    ASSERT_TRUE(std::holds_alternative<data::DataError>(cut));
    EXPECT_NE(std::string(std::get<data::DataError>(cut).what()).find("the file was cut or rewritten"), std::string::npos)
        << std::get<data::DataError>(cut).what();
    EXPECT_TRUE(std::holds_alternative<data::DataError>(data::loadFrame(source, 0, {}))) << "every frame: the map no longer matches the file";
}

TEST(Lammps, ADumpStillBeingWrittenGainsEachTimestepOnceItIsComplete) {
    test::TempDir dir;
    auto step = [](int t) { return "ITEM: TIMESTEP\n" + std::to_string(t) + "\nITEM: TIME\n" + std::to_string(t * 0.005) + "\n" + header(t, 2, kBox, "id type x y z").substr(header(t, 2, kBox, "id type x y z").find("ITEM: NUMBER")) + "1 1 1 1 1\n2 1 2 2 2\n"; };
    const std::string last = step(20);
    // Opened while its second timestep is half written: one timestep, the other waits.
    const std::string path = dir.write("live.dump", step(0) + step(10).substr(0, 40));
    auto opened = data::openSource(path);
    ASSERT_TRUE(std::holds_alternative<std::unique_ptr<data::ParticleSource>>(opened)) << std::get<data::DataError>(opened).what();
    auto& source = *std::get<std::unique_ptr<data::ParticleSource>>(opened);
    EXPECT_TRUE(source.followable());
    EXPECT_EQ(source.frameCount(), 1u);
    EXPECT_EQ(source.frameLabel(0).step, 0u);
    EXPECT_EQ(source.refresh(), 0u) << "nothing appended";
    {
        std::ofstream out(path, std::ios::app);
        out << step(10).substr(40) << last.substr(0, last.size() - 2);  // the third's last line without its end
    }
    EXPECT_EQ(source.refresh(), 1u);
    EXPECT_EQ(source.frameCount(), 2u);
    EXPECT_EQ(source.frameLabel(1).step, 10u);
    ASSERT_TRUE(source.frameLabel(1).time.has_value()) << "ITEM: TIME is the time label";
    EXPECT_NEAR(*source.frameLabel(1).time, 0.05, 1e-9);
    ASSERT_TRUE(std::holds_alternative<data::ParticleSet>(data::loadFrame(source, 1, {})));
    {
        std::ofstream out(path, std::ios::app);
        out << last.substr(last.size() - 2);
    }
    EXPECT_EQ(source.refresh(), 1u);
    const auto third = data::loadFrame(source, 2, {});
    ASSERT_TRUE(std::holds_alternative<data::ParticleSet>(third));
    EXPECT_FLOAT_EQ(std::get<data::ParticleSet>(third).positions[1].x, 2.0f) << "the last number whole, not the half seen before";
    // Rewritten in place and longer than before: refused from then on, every timestep.
    {
        std::ofstream out(path, std::ios::trunc);
        for (int t = 100; t < 110; ++t) out << step(t);
    }
    EXPECT_THROW(source.refresh(), data::DataError);
    EXPECT_EQ(source.frameCount(), 3u);
    EXPECT_TRUE(std::holds_alternative<data::DataError>(data::loadFrame(source, 0, {})));
}

TEST(Lammps, ATimestepOfNoAtomsIsAnEmptySet) {
    test::TempDir dir;
    const std::string path = dir.write("none.dump", header(0, 0, kBox, "id type x y z") + header(10, 1, kBox, "id type x y z") + "1 1 1 2 3\n");
    EXPECT_EQ(loadSet(path, 0).size(), 0u);
    EXPECT_EQ(loadSet(path, 1).size(), 1u);
}

TEST(Lammps, EveryCoreParsesARunOfTheAtomsAndTheSetIsTheOneOfOnePass) {
    // 200k atoms (~8 MB: several runs), elements first seen in different runs, non-finite atoms
    // skipped in several runs, a colour column.
    test::TempDir dir;
    const int n = 200000;
    std::string text = header(0, n, kBox, "id element x y z c_pe");
    const char* elements[] = {"Cu", "Zr", "Al", "O"};
    for (int i = 0; i < n; ++i) {
        const char* e = i < n / 2 ? elements[i % 2] : elements[i % 4];  // Al and O first seen half way
        const std::string x = i % 49999 == 7 ? "nan" : std::to_string(0.001 * (i % 9973));
        text += std::to_string(i + 1) + " " + e + " " + x + " " + std::to_string(0.002 * (i % 7919)) + " 1.5 " + std::to_string(-0.5 * i) + "\n";
    }
    const std::string path = dir.write("big.dump", text);
    const data::ParticleSet a = test::expectParallelEqualsOnePass(path, "c_pe");
    EXPECT_EQ(a.size(), static_cast<std::size_t>(n - 4)) << "the 4 nan atoms are skipped";
    EXPECT_EQ(a.skippedNonFinite, 4u);
    ASSERT_EQ(a.types.size(), 4u);
    EXPECT_EQ(a.types[2].name, "Al") << "numbered in order of first appearance";
    data::LoadOptions one, many;
    one.threads = 1;
    many.threads = 4;
    // A bad line in a later run is reported by its own line number.
    std::string bad = text;
    const std::size_t line = 150000;
    std::size_t at = 0;
    for (std::size_t k = 0; k < line + 8; ++k) at = bad.find('\n', at) + 1;  // the start of file line `line` + 9
    bad.replace(at, bad.find(' ', at) - at + 1, "");  // drop its id column
    const std::string badPath = dir.write("bad.dump", bad);
    EXPECT_NE(loadError(badPath, 0, many).find("line " + std::to_string(line + 9) + ": expected 6 columns, found 5"), std::string::npos)
        << loadError(badPath, 0, many);
    EXPECT_EQ(loadError(badPath, 0, many), loadError(badPath, 0, one));
}

} // namespace
} // namespace glyphcast
