// Reading a timestep in shares (renderer/dist/Shares.h, data::LoadOptions::share): LAMMPS
// dumps, XYZ files and MMPLD frames, MPI-free, the shares read one after another on one
// process. Merged, they are the timestep read whole: the same particles in the same order, the
// same type table (names met in other shares, types no share but one uses, mean radii), keys,
// colour range, skipped rows, bounds and typical radius.

#include "renderer/data/Mmpld.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/dist/Shares.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

namespace glyphcast::dist {
namespace {

std::unique_ptr<data::ParticleSource> openOrFail(const std::string& path) {
    auto opened = data::openSource(path);
    if (auto* e = std::get_if<data::DataError>(&opened)) ADD_FAILURE() << e->what();
    return std::move(std::get<std::unique_ptr<data::ParticleSource>>(opened));
}

bool sameType(const data::ParticleType& a, const data::ParticleType& b) { return a.name == b.name && a.radius == b.radius && a.colour == b.colour; }

// Reads `path`'s timestep `frame` in `shares` shares, merges them as the ranks would, and checks
// the merged shares against the timestep read whole.
void expectSharesMakeTheWhole(const std::string& path, const data::LoadOptions& options, unsigned shares, std::size_t frame = 0) {
    SCOPED_TRACE(path + " in " + std::to_string(shares) + " shares");
    auto source = openOrFail(path);
    const data::ParticleSet whole = source->loadFrame(frame, options);
    std::vector<data::ParticleSet> parts;
    std::vector<ShareSummary> summaries;
    for (unsigned k = 0; k < shares; ++k) {
        data::LoadOptions o = options;
        o.share = data::LoadShare{k, shares};
        parts.push_back(source->loadFrame(frame, o));
        ASSERT_TRUE(parts.back().share) << "share " << k << " was read whole";
        summaries.push_back(decodeSummary(encodeSummary(summarize(parts.back()))));
    }
    std::vector<data::WholeSetFacts> facts;
    std::vector<float> slots(kTypicalRadiusSlots, 0.0f), mine;
    std::uint64_t total = 0;
    for (unsigned k = 0; k < shares; ++k) {
        data::ParticleSet& p = parts[k];
        finishShare(p, summaries, k, options, path);
        EXPECT_FALSE(p.share);
        const std::uint64_t first = keptBefore(summaries, k);
        EXPECT_EQ(first, total);
        typicalRadiusSlots(p, first, mine);
        for (std::size_t i = 0; i < slots.size(); ++i) slots[i] += mine[i];
        facts.push_back(p.wholeFacts());
        // The share's particles are the whole's at [first, first + size).
        ASSERT_LE(first + p.size(), whole.size());
        ASSERT_EQ(p.types.size(), whole.types.size()) << "share " << k;
        for (std::size_t t = 0; t < whole.types.size(); ++t) EXPECT_TRUE(sameType(p.types[t], whole.types[t])) << "share " << k << " type " << t << ": " << p.types[t].name << " " << p.types[t].radius << " against " << whole.types[t].name << " " << whole.types[t].radius;
        if (p.size() > 0) {
            EXPECT_EQ(p.typeIds.empty(), whole.typeIds.empty());
            EXPECT_EQ(p.radii.empty(), whole.radii.empty());
            EXPECT_EQ(p.keys.empty(), whole.keys.empty());
            EXPECT_EQ(p.keysAreIds, whole.keysAreIds);
        }
        EXPECT_EQ(p.origin, whole.origin);
        EXPECT_EQ(p.skippedNonFinite, whole.skippedNonFinite);
        ASSERT_EQ(p.attribute.has_value(), whole.attribute.has_value());
        if (p.attribute) {
            EXPECT_EQ(p.attribute->min, whole.attribute->min);
            EXPECT_EQ(p.attribute->max, whole.attribute->max);
        }
        for (std::size_t i = 0; i < p.size(); ++i) {
            const std::size_t w = first + i;
            ASSERT_EQ(p.positions[i], whole.positions[w]) << "share " << k << " particle " << i;
            EXPECT_EQ(p.typeOf(i), whole.typeOf(w));
            EXPECT_EQ(p.radiusOf(i), whole.radiusOf(w));
            if (!p.keys.empty()) {
                EXPECT_EQ(p.keys[i], whole.keys[w]);
            }
            if (p.attribute) {
                const float a = p.attribute->values[i], b = whole.attribute->values[w];
                EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b)));
            }
        }
        total += p.size();
    }
    EXPECT_EQ(total, whole.size());
    const data::WholeSetFacts merged = mergeWholeFacts(facts, typicalRadiusOf(slots, total, parts.front()));
    const data::WholeSetFacts expected = whole.wholeFacts();
    EXPECT_EQ(merged.particles, expected.particles);
    EXPECT_EQ(merged.localBounds.lo, expected.localBounds.lo);
    EXPECT_EQ(merged.localBounds.hi, expected.localBounds.hi);
    EXPECT_EQ(merged.sphereBounds.lo, expected.sphereBounds.lo);
    EXPECT_EQ(merged.sphereBounds.hi, expected.sphereBounds.hi);
    EXPECT_EQ(merged.typicalRadius, expected.typicalRadius);
}

const unsigned kShareCounts[] = {1, 2, 3, 5, 16};

// Element names met first in late rows, an unknown element (categorical colour by its place in
// the table), a radius column (the types' mean radii), ids, a NaN row and a colour column.
std::string elementDump(std::size_t atoms) {
    std::ostringstream s;
    s << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n" << atoms << "\nITEM: BOX BOUNDS pp pp pp\n0 40\n0 40\n0 40\nITEM: ATOMS id element x y z radius c_pe\n";
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.0, 40.0), r(0.3, 1.4);
    for (std::size_t i = 0; i < atoms; ++i) {
        const char* e = i < atoms / 2 ? (i % 3 ? "C" : "O") : i < 3 * atoms / 4 ? (i % 2 ? "Xq" : "C") : (i % 5 ? "Fe" : "H");
        if (i == atoms / 3) s << i + 7 << " N nan 1 1 0.5 -2\n";
        else s << i + 7 << ' ' << e << ' ' << u(rng) << ' ' << u(rng) << ' ' << u(rng) << ' ' << r(rng) << ' ' << (i == 5 ? std::string("nan") : std::to_string(std::sin(0.01 * static_cast<double>(i)))) << "\n";
    }
    return s.str();
}

TEST(Shares, LammpsSharesWithElementNamesMakeTheWholeTimestep) {
    test::TempDir dir;
    const std::string path = dir.write("elements.lammpstrj", elementDump(997));
    data::LoadOptions options;
    options.keepKeys = true;
    options.threads = 2;  // more than one run a share
    options.colourBy = "c_pe";
    for (unsigned n : kShareCounts) expectSharesMakeTheWhole(path, options, n);
    // Radii dropped: the types' mean radii are what every particle is drawn with.
    options.perParticleRadius = false;
    options.colourBy.clear();
    for (unsigned n : {3u, 7u}) expectSharesMakeTheWhole(path, options, n);
}

TEST(Shares, LammpsSharesWithTypeNumbersAndNoIdsKeepPlacesAndCompactTheTable) {
    // Type 2 never appears (compacted away in the whole timestep), type 5 only in its last rows
    // (the early shares' tables are shorter), no id column (keys are places, NaN rows counted).
    std::ostringstream s;
    const std::size_t atoms = 400;
    s << "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\n" << atoms << "\nITEM: BOX BOUNDS pp pp pp\n-5 5\n-5 5\n-5 5\nITEM: ATOMS type x y z\n";
    for (std::size_t i = 0; i < atoms; ++i) {
        const int type = i > 390 ? 5 : i % 2 ? 1 : 3;
        if (i % 97 == 13) s << type << " 1 inf 0\n";
        else s << type << ' ' << std::sin(0.1 * static_cast<double>(i)) * 4 << ' ' << std::cos(0.07 * static_cast<double>(i)) * 4 << ' ' << 0.01 * static_cast<double>(i) << "\n";
    }
    test::TempDir dir;
    const std::string path = dir.write("numbers.dump", s.str());
    data::LoadOptions options;
    options.keepKeys = true;
    for (unsigned n : kShareCounts) expectSharesMakeTheWhole(path, options, n);
    // A radius override: every type's radius, in every share.
    options.radius = 0.75f;
    expectSharesMakeTheWhole(path, options, 4);
}

TEST(Shares, MoreSharesThanRowsLeaveSomeSharesEmpty) {
    test::TempDir dir;
    const std::string path = dir.write("three.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
                                                     "ITEM: ATOMS id type x y z\n1 1 0 0 0\n2 2 0.5 0.5 0.5\n3 1 1 1 1");  // no final newline
    data::LoadOptions options;
    options.keepKeys = true;
    for (unsigned n : {2u, 3u, 5u, 16u}) expectSharesMakeTheWhole(path, options, n);
}

TEST(Shares, MmpldSharesAcrossListsMakeTheWholeFrame) {
    // Three lists (one per type): per-particle radii, an intensity, a NaN position.
    data::ParticleSet set;
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-20.0f, 20.0f), r(0.2f, 0.9f);
    set.types = {data::ParticleType{"a", 0.5f, {255, 0, 0, 255}}, data::ParticleType{"b", 0.7f, {0, 255, 0, 255}}, data::ParticleType{"c", 0.4f, {0, 0, 255, 255}}};
    set.attribute = data::ParticleAttribute::accumulating("intensity");
    for (int i = 0; i < 1500; ++i) {
        set.positions.push_back(i == 700 ? glm::vec3(std::nanf(""), 0, 0) : glm::vec3(u(rng), u(rng), u(rng)));
        set.typeIds.push_back(static_cast<std::uint8_t>(i < 200 ? 0 : i < 1300 ? 1 : 2));
        set.radii.push_back(r(rng));
        set.attribute->append(std::sin(0.02f * static_cast<float>(i)));
    }
    set.attribute->finishRange();
    test::TempDir dir;
    const std::string path = dir.file("lists.mmpld");
    data::mmpld::write(path, {data::mmpld::frameFromParticles(set)});
    data::LoadOptions options;
    options.keepKeys = true;
    options.colourBy = "intensity";
    for (unsigned n : kShareCounts) expectSharesMakeTheWhole(path, options, n);
    options.perParticleRadius = false;
    options.colourBy.clear();
    expectSharesMakeTheWhole(path, options, 6);
}

TEST(Shares, XyzSharesFarFromTheOriginMakeTheWholeFrame) {
    // Species met first late, a radius and a colour column, a NaN row, and positions near 2e4:
    // the origin comes from the first atom, which every share reads.
    std::ostringstream s;
    const std::size_t atoms = 700;
    s << atoms << "\nProperties=species:S:1:pos:R:3:radius:R:1:charge:R:1\n";
    for (std::size_t i = 0; i < atoms; ++i) {
        const double t = static_cast<double>(i);
        const char* e = i < 300 ? "O" : i < 500 ? (i % 2 ? "H" : "Zz") : "Cl";
        if (i == 250) s << "O nan 0 0 1 0\n";
        else s << e << ' ' << 20000.0 + std::fmod(t * 0.618, 1.0) * 30 << ' ' << -15000.0 + std::fmod(t * 0.754, 1.0) * 30 << ' ' << 3.0 + std::fmod(t * 0.57, 1.0) * 30
               << ' ' << 0.3 + 0.01 * static_cast<double>(i % 50) << ' ' << std::cos(t) << "\n";
    }
    test::TempDir dir;
    const std::string path = dir.write("far.xyz", s.str());
    data::LoadOptions options;
    options.keepKeys = true;
    options.threads = 3;
    options.colourBy = "charge";
    for (unsigned n : kShareCounts) expectSharesMakeTheWhole(path, options, n);
}

TEST(Shares, ASeriesOfOneFileATimestepSharesEachFile) {
    // dump.*.lammpstrj: each timestep a file of its own, read in shares as that file's format is.
    test::TempDir dir;
    dir.write("dump.0.lammpstrj", elementDump(300));
    dir.write("dump.100.lammpstrj", elementDump(500));
    const std::string pattern = dir.file("dump.*.lammpstrj");
    data::LoadOptions options;
    options.keepKeys = true;
    for (unsigned n : {2u, 3u})
        for (std::size_t frame : {0u, 1u}) expectSharesMakeTheWhole(pattern, options, n, frame);
}

TEST(Shares, ACompressedDumpIsReadWhole) {
    // A gzip dump has no byte ranges to share: each rank reads it whole (share unset), and the
    // ranks keep their rows of it.
    test::TempDir dir;
    const std::string plain = dir.write("small.dump", elementDump(50));
    ASSERT_EQ(std::system(("gzip -k " + plain).c_str()), 0);
    auto source = openOrFail(plain + ".gz");
    data::LoadOptions o;
    o.share = data::LoadShare{1, 2};
    const data::ParticleSet set = source->loadFrame(0, o);
    EXPECT_FALSE(set.share);
    EXPECT_EQ(set.size(), 49u);  // the NaN row skipped
}

TEST(Shares, ASummaryCutShortIsRefused) {
    ShareSummary s;
    s.names = {"C", "O"};
    s.types.resize(2);
    const std::string bytes = encodeSummary(s);
    EXPECT_EQ(decodeSummary(bytes).names, s.names);
    EXPECT_THROW(decodeSummary(std::string_view(bytes).substr(0, bytes.size() - 3)), std::runtime_error);
    EXPECT_THROW(decodeSummary(bytes + "x"), std::runtime_error);
}

TEST(Shares, ABadRowNamesItsByteWhereLinesAreNotCounted) {
    test::TempDir dir;
    std::string text = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n4\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id type x y z\n1 1 0 0 0\n2 1 0 0 0\n3 1 0 zero 0\n4 1 0 0 0\n";
    const std::string path = dir.write("bad.dump", text);
    auto source = openOrFail(path);
    int failed = 0;
    for (unsigned k = 0; k < 2; ++k) {
        data::LoadOptions o;
        o.share = data::LoadShare{k, 2};
        try {
            source->loadFrame(0, o);
        } catch (const data::DataError& e) {
            ++failed;
            EXPECT_EQ(e.where(), data::DataError::byte(text.find("3 1 0 zero"))) << e.what();
        }
    }
    EXPECT_EQ(failed, 1);  // the share that holds the row
}

} // namespace
} // namespace glyphcast::dist
