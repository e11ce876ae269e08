// Quantized positions: the lattice is exact in float, no centre moves more than half a step, the
// grid's boxes still hold every sphere, and the set takes 6 B a position.

#include "renderer/data/CellGrid.h"
#include "renderer/data/Quantize.h"
#include "renderer/data/Synthetic.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace glyphcast {
namespace {

bool isPowerOfTwo(float v) {
    int e = 0;
    return v > 0 && std::frexp(v, &e) == 0.5f;
}

TEST(Quantize, LatticeIsExactInFloatAndSpansTheRange) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> centre(-1e7, 1e7), logSize(-6, 4);
    for (int k = 0; k < 2000; ++k) {
        // Boxes from a micron to 10 km wide, near zero and up to 1e7 away.
        const double scale = k % 4 == 0 ? 0.0 : 1.0;
        const glm::dvec3 c(centre(rng) * scale, centre(rng) * scale * 1e-3, centre(rng) * scale);
        const glm::dvec3 size(std::pow(10.0, logSize(rng)), std::pow(10.0, logSize(rng)), k % 7 == 0 ? 0.0 : std::pow(10.0, logSize(rng)));
        const glm::vec3 lo(c), hi(c + size);
        const data::QuantBox box = data::latticeFor(lo, hi);
        for (int a = 0; a < 3; ++a) {
            ASSERT_TRUE(isPowerOfTwo(box.step[a])) << box.step[a];
            EXPECT_EQ(std::fmod(double(box.lo[a]), double(box.step[a])), 0.0) << "lo is a multiple of the step";
            EXPECT_LE(box.lo[a], lo[a]);
            EXPECT_GE(double(box.lo[a]) + 65535.0 * box.step[a], double(hi[a])) << "65535 steps reach hi";
            // Every lattice point is a float: the float decode equals the exact one.
            for (std::uint32_t q : {0u, 1u, 255u, 32768u, 65534u, 65535u}) {
                const double exact = double(box.lo[a]) + double(q) * double(box.step[a]);
                if (exact > double(hi[a]) + box.step[a]) continue;  // past the range: not used
                EXPECT_EQ(double(box.lo[a] + float(q) * box.step[a]), exact);
            }
            // No coarser than it must be: twice the range's step or float's own resolution there.
            const double need = std::max((double(hi[a]) - lo[a]) / 65534.0, std::max(std::abs(double(lo[a])), std::abs(double(hi[a]))) * 0x1p-24);
            EXPECT_LE(box.step[a], std::max(2.0 * need, 0x1p-100));
        }
    }
}

TEST(Quantize, CentresMoveLessThanHalfAStepAndBoxesStillHoldTheSpheres) {
    for (const char* kind : {"crack", "random", "ablation"}) {
        data::ParticleSet s = data::generateSynthetic({kind, 30000, 3, 2.0});
        data::CellGrid g = data::CellGrid::build(s, {6, 6, 6});
        const data::ParticleSet before = s;
        const data::QuantizeReport report = data::quantizePositions(s, g);
        ASSERT_TRUE(s.isQuantized());
        EXPECT_TRUE(s.positions.empty());
        ASSERT_EQ(s.size(), before.size());
        EXPECT_EQ(s.quantized.boxes.size(), g.blocks().size()) << "a lattice per grid block";
        double largest = 0;
        s.forEachPosition([&](std::size_t i, const glm::vec3& p) {
            const data::QuantBox& box = s.quantized.boxes[s.quantized.boxOf(i)];
            for (int a = 0; a < 3; ++a) EXPECT_LE(std::abs(double(p[a]) - before.positions[i][a]), 0.5 * box.step[a]) << kind << " particle " << i;
            EXPECT_EQ(p, s.positionOf(i));
            largest = std::max(largest, glm::length(glm::dvec3(p) - glm::dvec3(before.positions[i])));
        });
        EXPECT_DOUBLE_EQ(report.largestError, largest);
        EXPECT_GT(report.largestError, 0.0);
        EXPECT_LT(report.largestErrorInRadii, 1e-3) << kind << ": blocks of 128 are a few radii wide";
        // The refitted boxes hold the moved spheres, so culling stays conservative.
        for (const data::GridCell& cell : g.cells())
            for (std::uint64_t i = cell.begin; i < cell.begin + cell.count; ++i) {
                const glm::dvec3 p(s.positionOf(i));
                const double r = s.radiusOf(i);
                EXPECT_TRUE(cell.bounds.contains(p - glm::dvec3(r)) && cell.bounds.contains(p + glm::dvec3(r))) << kind << " particle " << i;
                const data::BlockBox& b = g.blocks()[cell.firstBlock + (i - cell.begin) / data::kBlockParticles];
                for (int a = 0; a < 3; ++a) EXPECT_TRUE(b.lo[a] <= p[a] - r && p[a] + r <= b.hi[a]) << kind << " particle " << i;
            }
        EXPECT_EQ(s.typeIds, before.typeIds) << "nothing but the positions changes";
        EXPECT_EQ(s.localCentreBounds().size().x > 0, true);
    }
}

TEST(Quantize, SixBytesAPositionPlusTheLattices) {
    data::ParticleSet s = data::generateSynthetic({"crack", 200000, 1, 2.0});
    const double floatBytes = s.bytesPerParticle();
    data::CellGrid g = data::CellGrid::build(s, {15, 15, 15});
    data::quantizePositions(s, g);
    // 6 B offsets and 28 B a lattice of at most 128 particles (plus the type byte, if any).
    const double lattices = double(s.quantized.boxes.size()) * 28.0 / double(s.size());
    // At most one partly filled block a cell: 28 / 128 B a particle, and 28 B a non-empty cell.
    EXPECT_LE(lattices, 28.0 / 128.0 + 28.0 * double(g.nonEmptyCells()) / double(s.size()));
    EXPECT_NEAR(s.bytesPerParticle(), floatBytes - 6.0 + lattices, 1e-9);
}

TEST(Quantize, FarFromTheOriginTheStepIsFloatResolution) {
    // A block 1 unit wide at 1e6: float resolution there (1/16) is coarser than 1/65535, so the
    // lattice cannot be finer than float itself: positions stay where float put them.
    data::ParticleSet s;
    for (int i = 0; i < 100; ++i) s.positions.emplace_back(1e6f + 0.0625f * float(i % 16), 2e6f, -3e6f + 0.125f * float(i / 16));
    data::CellGrid g = data::CellGrid::build(s, {1, 1, 1});
    const data::ParticleSet before = s;
    const data::QuantizeReport report = data::quantizePositions(s, g);
    EXPECT_EQ(report.largestError, 0.0) << "every float position is on the lattice";
    for (std::size_t i = 0; i < s.size(); ++i) EXPECT_EQ(s.positionOf(i), before.positions[i]);
}

TEST(Quantize, StorageNames) {
    EXPECT_EQ(data::parsePositionStorage("float"), data::PositionStorage::Float);
    EXPECT_EQ(data::parsePositionStorage("16bit"), data::PositionStorage::Quantized16);
    EXPECT_FALSE(data::parsePositionStorage("half"));
    EXPECT_EQ(data::positionStorageName(data::PositionStorage::Quantized16), "16bit");
}

} // namespace
} // namespace glyphcast
