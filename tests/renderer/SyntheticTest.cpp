#include "renderer/data/ParticleSource.h"
#include "renderer/data/Synthetic.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace glyphcast {
namespace {

TEST(Synthetic, ExactCountsForEveryKind) {
    for (const char* kind : {"crack", "ablation", "random", "liquid"})
        for (std::uint64_t n : {1ull, 7ull, 1000ull, 54321ull}) {
            const data::ParticleSet s = data::generateSynthetic({kind, n, 3, 2.0});
            EXPECT_EQ(s.size(), n) << kind;
            EXPECT_EQ(s.skippedNonFinite, 0u);
        }
}

TEST(Synthetic, TheColumnsAreTheHeightAndTheDistanceFromTheCentre) {
    auto src = std::get<std::unique_ptr<data::ParticleSource>>(data::openSource("synthetic:ablation?n=5000"));
    EXPECT_EQ(src->attributeNames(), (std::vector<std::string>{"height", "radial"}));
    data::LoadOptions o;
    o.colourBy = "height";
    const data::ParticleSet h = std::get<data::ParticleSet>(data::loadFrame(*src, 0, o));
    ASSERT_TRUE(h.attribute);
    for (std::size_t i = 0; i < h.size(); i += 97) EXPECT_FLOAT_EQ(h.attribute->values[i], static_cast<float>(h.origin.z + h.positions[i].z));
    EXPECT_FLOAT_EQ(h.attribute->min, static_cast<float>(h.centreBounds().lo.z));
    o.colourBy = "radial";
    const data::ParticleSet r = std::get<data::ParticleSet>(data::loadFrame(*src, 0, o));
    EXPECT_GE(r.attribute->min, 0.0f);
    o.colourBy = "vx";
    EXPECT_TRUE(std::holds_alternative<data::DataError>(data::loadFrame(*src, 0, o)));
}

TEST(Synthetic, DeterministicPerSeed) {
    for (const char* kind : {"crack", "ablation", "random", "liquid"}) {
        const data::ParticleSet a = data::generateSynthetic({kind, 20000, 11, 2.0});
        const data::ParticleSet b = data::generateSynthetic({kind, 20000, 11, 2.0});
        const data::ParticleSet c = data::generateSynthetic({kind, 20000, 12, 2.0});
        EXPECT_EQ(a.positions, b.positions) << kind;
        EXPECT_EQ(a.typeIds, b.typeIds) << kind;
        EXPECT_NE(a.positions, c.positions) << kind;
    }
}

TEST(Synthetic, OneTypeCrackStoresTwelveBytesPerParticle) {
    const data::ParticleSet s = data::generateSynthetic({"crack", 1'000'000, 1, 2.0});
    EXPECT_EQ(s.types.size(), 1u);
    EXPECT_TRUE(s.typeIds.empty());
    EXPECT_TRUE(s.radii.empty());
    EXPECT_TRUE(s.colours.empty());
    EXPECT_DOUBLE_EQ(s.bytesPerParticle(), 12.0);
}

TEST(Synthetic, MultiTypeSetsStoreOneByteOfType) {
    const data::ParticleSet a = data::generateSynthetic({"ablation", 100'000, 1, 2.0});
    EXPECT_EQ(a.types.size(), 2u);
    EXPECT_DOUBLE_EQ(a.bytesPerParticle(), 13.0);
    const data::ParticleSet r = data::generateSynthetic({"random", 100'000, 1, 2.0});
    EXPECT_EQ(r.types.size(), 4u);
    EXPECT_DOUBLE_EQ(r.bytesPerParticle(), 13.0);
}

TEST(Synthetic, CrackHasAGapAndTheCrystalIsDense) {
    const data::ParticleSet s = data::generateSynthetic({"crack", 200'000, 1, 2.0});
    const protocol::Box3 b = s.centreBounds();
    const double cx = b.centre().x, top = b.hi.y, h = b.size().y;
    // Near the top face at mid-width (inside the crack mouth) there are no atoms.
    std::size_t inMouth = 0, nearMouth = 0;
    for (const glm::vec3& p : s.positions) {
        if (p.y > top - 0.1 * h && std::abs(p.x - cx) < 0.02 * h) ++inMouth;
        if (p.y > top - 0.1 * h && std::abs(p.x - cx - 0.2 * h) < 0.02 * h) ++nearMouth;
    }
    EXPECT_EQ(inMouth, 0u);
    EXPECT_GT(nearMouth, 100u);
    // fcc density 4 / a^3, within the jitter and the crack's share.
    const double volume = b.size().x * b.size().y * b.size().z;
    const double density = static_cast<double>(s.size()) / volume;
    EXPECT_NEAR(density, 4.0 / std::pow(data::kAluminiumLattice, 3), 0.15 * 4.0 / std::pow(data::kAluminiumLattice, 3));
}

TEST(Synthetic, TheLiquidIsDenseUnorderedAndSpreadInRadius) {
    const data::ParticleSet s = data::generateSynthetic({"liquid", 27000, 5, 2.0});
    ASSERT_EQ(s.types.size(), 4u);
    ASSERT_EQ(s.radii.size(), s.size());
    // Each radius within +-10% of its type's, and the spread used.
    float lo = 10, hi = 0;
    std::array<std::size_t, 4> counts{};
    for (std::size_t i = 0; i < s.size(); ++i) {
        const float r = s.radii[i], t = s.types[s.typeOf(i)].radius;
        EXPECT_GE(r, 0.9f * t - 1e-5f);
        EXPECT_LE(r, 1.1f * t + 1e-5f);
        lo = std::min(lo, r);
        hi = std::max(hi, r);
        ++counts[s.typeOf(i)];
    }
    EXPECT_LT(lo, 1.0f);  // H at its smallest
    EXPECT_GT(hi, 1.8f);  // C at its largest
    EXPECT_NEAR(static_cast<double>(counts[1]) / static_cast<double>(s.size()), 0.5, 0.02);  // half of the atoms H
    // Water's atom density, about 0.1 an A^3, inside the block (away from its faces).
    const protocol::Box3 b = s.centreBounds();
    const glm::dvec3 lo3 = b.lo + 0.25 * b.size(), hi3 = b.hi - 0.25 * b.size();
    std::size_t inside = 0;
    for (const glm::vec3& p : s.positions)
        if (glm::all(glm::greaterThanEqual(glm::dvec3(p), lo3)) && glm::all(glm::lessThanEqual(glm::dvec3(p), hi3))) ++inside;
    const glm::dvec3 e = hi3 - lo3;
    EXPECT_NEAR(static_cast<double>(inside) / (e.x * e.y * e.z), 0.1, 0.01);
    // No order left: the nearest-neighbour distances spread (a lattice would give 2.15 A each).
    std::vector<double> nearest;
    for (std::size_t i = 0; i < s.size(); i += 97) {
        double d = 1e9;
        for (std::size_t j = 0; j < s.size(); ++j)
            if (j != i) d = std::min(d, static_cast<double>(glm::distance(s.positions[i], s.positions[j])));
        nearest.push_back(d);
    }
    double mean = 0, var = 0;
    for (double d : nearest) mean += d / static_cast<double>(nearest.size());
    for (double d : nearest) var += (d - mean) * (d - mean) / static_cast<double>(nearest.size());
    EXPECT_GT(std::sqrt(var), 0.2) << "mean nearest neighbour " << mean;
    EXPECT_LT(*std::min_element(nearest.begin(), nearest.end()), 1.5);
}

TEST(Synthetic, SpecParametersAndErrors) {
    auto ok = data::openSource("synthetic:random?n=1e3&seed=5");
    ASSERT_TRUE(std::holds_alternative<std::unique_ptr<data::ParticleSource>>(ok)) << std::get<data::DataError>(ok).what();
    auto& src = *std::get<std::unique_ptr<data::ParticleSource>>(ok);
    auto set = data::loadFrame(src, 0, {});
    ASSERT_TRUE(std::holds_alternative<data::ParticleSet>(set));
    EXPECT_EQ(std::get<data::ParticleSet>(set).size(), 1000u);

    struct Case {
        const char* spec;
        const char* error;
    };
    for (const Case& c : {Case{"synthetic:donut", "unknown synthetic data set"}, Case{"synthetic:crack?n=0", "n must be at least 1"},
                          Case{"synthetic:crack?n=abc", "n=abc is not a whole number"}, Case{"synthetic:crack?n=1.5", "is not a whole number"},
                          Case{"synthetic:crack?size=3", "unknown parameter \"size\""}, Case{"synthetic:crack?aspect=0", "aspect must be"}}) {
        auto r = data::openSource(c.spec);
        ASSERT_TRUE(std::holds_alternative<data::DataError>(r)) << c.spec;
        EXPECT_NE(std::string(std::get<data::DataError>(r).what()).find(c.error), std::string::npos) << std::get<data::DataError>(r).what();
    }
}

TEST(ParticleSet, CompactTypesDropsUnusedAndSingleTypeIds) {
    data::ParticleSet s;
    s.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
    s.types = {{"a", 1, {}}, {"b", 2, {}}, {"c", 3, {}}};
    s.typeIds = {2, 0, 2};
    s.compactTypes();
    ASSERT_EQ(s.types.size(), 2u);
    EXPECT_EQ(s.types[0].name, "a");
    EXPECT_EQ(s.types[1].name, "c");
    EXPECT_EQ(s.typeIds, (data::ParticleArray<std::uint8_t>{1, 0, 1}));
    s.typeIds = {1, 1, 1};
    s.compactTypes();
    EXPECT_TRUE(s.typeIds.empty());
    ASSERT_EQ(s.types.size(), 1u);
    EXPECT_EQ(s.types[0].name, "c");
    EXPECT_FLOAT_EQ(s.maxRadius(), 3.0f);
    EXPECT_EQ(s.sphereBounds().lo, glm::dvec3(-3, -3, -3));
    EXPECT_EQ(s.sphereBounds().hi, glm::dvec3(5, 3, 3));
}

} // namespace
} // namespace glyphcast
