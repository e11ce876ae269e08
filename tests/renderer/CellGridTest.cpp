#include "renderer/view/CellCulling.h"
#include "renderer/data/CellGrid.h"
#include "renderer/data/PreparedFrame.h"
#include "renderer/data/Quantize.h"
#include "renderer/data/Synthetic.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <random>
#include <set>

namespace glyphcast {
namespace {

TEST(CellGrid, EveryParticleIsInItsCellsRangeAndBox) {
    data::ParticleSet s = data::generateSynthetic({"random", 20000, 4, 2.0});
    std::multiset<std::tuple<float, float, float, int>> before;
    for (std::size_t i = 0; i < s.size(); ++i) before.emplace(s.positions[i].x, s.positions[i].y, s.positions[i].z, int(s.typeOf(i)));
    const data::CellGrid g = data::CellGrid::build(s, {7, 5, 3});
    ASSERT_EQ(g.cells().size(), 105u);
    std::uint64_t total = 0, next = 0;
    const glm::dvec3 cellSize = g.domain().size() / glm::dvec3(7, 5, 3);
    for (std::size_t c = 0; c < g.cells().size(); ++c) {
        const data::GridCell& cell = g.cells()[c];
        EXPECT_EQ(cell.begin, next) << "cells are contiguous and in index order";
        next += cell.count;
        total += cell.count;
        const glm::ivec3 idx(static_cast<int>(c % 7), static_cast<int>(c / 7 % 5), static_cast<int>(c / 35));
        for (std::uint64_t i = cell.begin; i < cell.begin + cell.count; ++i) {
            const glm::dvec3 p(s.positions[i]);
            const double r = s.radiusOf(i);
            EXPECT_TRUE(cell.bounds.contains(p + glm::dvec3(r)) && cell.bounds.contains(p - glm::dvec3(r)));
            const glm::dvec3 rel = (p - g.domain().lo) / cellSize;
            for (int a = 0; a < 3; ++a) EXPECT_NEAR(std::clamp(rel[a], 0.0, double(glm::ivec3(7, 5, 3)[a]) - 1e-9), idx[a] + 0.5, 0.5 + 1e-4);
        }
    }
    EXPECT_EQ(total, s.size());
    // A permutation: the same particles with their types.
    std::multiset<std::tuple<float, float, float, int>> after;
    for (std::size_t i = 0; i < s.size(); ++i) after.emplace(s.positions[i].x, s.positions[i].y, s.positions[i].z, int(s.typeOf(i)));
    EXPECT_EQ(before, after);
}

TEST(CellGrid, CellBoxesAreTightAndEmptyCellsAreEmpty) {
    data::ParticleSet s;
    s.positions = {{0, 0, 0}, {10, 10, 10}, {1, 2, 3}};
    s.radii = {0.5f, 2.0f, 0.25f};
    const data::CellGrid g = data::CellGrid::build(s, {2, 2, 2});
    EXPECT_EQ(g.nonEmptyCells(), 2u);
    const data::GridCell& first = g.cells()[0];
    ASSERT_EQ(first.count, 2u);
    EXPECT_EQ(first.bounds.lo, glm::dvec3(-0.5));
    EXPECT_EQ(first.bounds.hi, glm::dvec3(1.5, 2.5, 3.5));  // tight box, inflated by the cell's largest radius
    EXPECT_TRUE(g.cells()[1].bounds.empty());
    EXPECT_EQ(g.cells()[7].count, 1u);
    EXPECT_EQ(s.radii[2], 2.0f) << "per-particle arrays move with their positions";
}

TEST(CellGrid, MortonOrderInsideACell) {
    data::ParticleSet s;
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(0, 1);
    for (int i = 0; i < 4096; ++i) s.positions.emplace_back(u(rng), u(rng), u(rng));
    data::CellGrid::build(s, {1, 1, 1});
    // Consecutive particles are close: mean step far below the random-order mean (~0.66).
    double step = 0;
    for (std::size_t i = 1; i < s.size(); ++i) step += glm::length(glm::dvec3(s.positions[i] - s.positions[i - 1]));
    EXPECT_LT(step / double(s.size() - 1), 0.12);
}

// The order a build leaves does not depend on the threads it ran on (each particle's cell,
// then Morton code, then position decide it), and the cells' runs are reported in order,
// each once, covering the set.
TEST(CellGrid, EveryThreadCountGivesTheSameOrder) {
    const data::ParticleSet original = data::generateSynthetic({"ablation", 150000, 3, 2.0});  // two types: the type ids move too
    data::ParticleSet one = original;
    data::GridBuildOptions single;
    single.threads = 1;
    const data::CellGrid g1 = data::CellGrid::build(one, {9, 7, 5}, single);
    for (unsigned threads : {2u, 3u, 8u}) {
        data::ParticleSet s = original;
        data::GridBuildOptions options;
        options.threads = threads;
        std::uint64_t next = 0;
        options.finished = [&](std::uint64_t begin, std::uint64_t end) {
            EXPECT_EQ(begin, next);
            EXPECT_GT(end, begin);
            next = end;
        };
        const data::CellGrid g = data::CellGrid::build(s, {9, 7, 5}, options);
        EXPECT_EQ(next, s.size()) << threads << " threads";
        EXPECT_TRUE(s.positions == one.positions) << threads << " threads";
        EXPECT_TRUE(s.typeIds == one.typeIds) << threads << " threads";
        ASSERT_EQ(g.blocks().size(), g1.blocks().size());
        for (std::size_t c = 0; c < g.cells().size(); ++c) {
            EXPECT_EQ(g.cells()[c].begin, g1.cells()[c].begin);
            EXPECT_EQ(g.cells()[c].bounds.lo, g1.cells()[c].bounds.lo);
        }
    }
}

// Quantizing while the grid is built (a Scene's way) gives what quantizing after it gives.
TEST(CellGrid, QuantizingWhileBuildingEqualsQuantizingAfter) {
    const data::ParticleSet original = data::generateSynthetic({"crack", 120000, 5, 2.0});
    data::ParticleSet after = original;
    data::CellGrid ga = data::CellGrid::build(after, {15, 15, 15});
    const data::QuantizeReport ra = data::quantizePositions(after, ga);
    data::ParticleSet during = original;
    data::QuantizeReport rd;
    data::GridBuildOptions options;
    options.quantize = true;
    options.report = &rd;
    options.threads = 2;
    const data::CellGrid gd = data::CellGrid::build(during, {15, 15, 15}, options);
    ASSERT_TRUE(during.isQuantized());
    EXPECT_TRUE(during.positions.empty());
    EXPECT_TRUE(during.quantized.offsets == after.quantized.offsets);
    EXPECT_EQ(during.quantized.firstOfBox, after.quantized.firstOfBox);
    ASSERT_EQ(during.quantized.boxes.size(), after.quantized.boxes.size());
    for (std::size_t b = 0; b < during.quantized.boxes.size(); ++b) {
        EXPECT_EQ(during.quantized.boxes[b].lo, after.quantized.boxes[b].lo);
        EXPECT_EQ(during.quantized.boxes[b].step, after.quantized.boxes[b].step);
        EXPECT_EQ(gd.blocks()[b].lo, ga.blocks()[b].lo);
        EXPECT_EQ(gd.blocks()[b].hi, ga.blocks()[b].hi);
    }
    EXPECT_EQ(rd.largestError, ra.largestError);
    EXPECT_EQ(rd.largestErrorInRadii, ra.largestErrorInRadii);
}

TEST(CellGrid, FlatAndSinglePointData) {
    data::ParticleSet flat;
    for (int i = 0; i < 100; ++i) flat.positions.emplace_back(static_cast<float>(i), 0.0f, 5.0f);
    const data::CellGrid g = data::CellGrid::build(flat, {10, 10, 10});
    std::uint64_t total = 0;
    for (const data::GridCell& c : g.cells()) total += c.count;
    EXPECT_EQ(total, 100u);
    data::ParticleSet one;
    one.positions = {{3, 3, 3}};
    EXPECT_EQ(data::CellGrid::build(one).nonEmptyCells(), 1u);
}

TEST(CellGrid, ShapedToTheData) {
    EXPECT_EQ(data::gridShapedTo({glm::dvec3(0), glm::dvec3(10)}), glm::ivec3(15));
    const glm::ivec3 slab = data::gridShapedTo({glm::dvec3(0), glm::dvec3(200, 10, 5)});
    EXPECT_EQ(slab, glm::ivec3(139, 7, 3)) << "cells near cubes (edge 1.44), about 15^3 of them";
    EXPECT_NEAR(double(slab.x) * slab.y * slab.z, 3375.0, 700.0);
    const glm::ivec3 flat = data::gridShapedTo({glm::dvec3(0), glm::dvec3(100, 100, 0)});
    EXPECT_EQ(flat.z, 1);
}

TEST(CellGrid, GridSpecs) {
    EXPECT_EQ(data::parseGridSpec("15")->resolution, glm::ivec3(15));
    EXPECT_EQ(data::parseGridSpec("60x20x10")->resolution, glm::ivec3(60, 20, 10));
    EXPECT_TRUE(data::parseGridSpec("auto")->shaped);
    EXPECT_EQ(data::parseGridSpec("auto")->resolve({glm::dvec3(0), glm::dvec3(200, 10, 5)}), glm::ivec3(139, 7, 3));
    EXPECT_EQ(data::parseGridSpec("60x20x10")->describe(), "60x20x10");
    for (const char* bad : {"0", "2000", "4x4", "4x4x0", "15cells", "", "auto2", "-3"}) EXPECT_FALSE(data::parseGridSpec(bad)) << bad;
}

// ---- a timestep gridded on the last one's layout (data::FrameLayout) ----

// Timestep t of a small trajectory: every particle (key k + 3) wobbles about its place, the set
// drifts in x, and the file lists the particles in another order each timestep (as LAMMPS
// does without dump_modify sort). Per-particle radii, colours and a column ride along.
data::ParticleSet trajectoryStep(const data::ParticleSet& base, int t, float wobble = 0.05f) {
    data::ParticleSet s = base;
    std::vector<std::uint32_t> order(base.size());
    std::iota(order.begin(), order.end(), 0u);
    std::shuffle(order.begin(), order.end(), std::mt19937(static_cast<unsigned>(t) + 11));
    s.keys.resize(s.size());
    s.radii.resize(s.size());
    s.colours.resize(s.size());
    s.attribute = data::ParticleAttribute{"pe", data::ParticleArray<float>(s.size()), 0.0f, 1.0f};
    for (std::size_t i = 0; i < s.size(); ++i) {
        const std::uint32_t k = order[i];
        const float w = wobble * std::sin(0.37f * static_cast<float>(k) + 1.3f * static_cast<float>(t));
        s.positions[i] = base.positions[k] + glm::vec3(w, -w, 0.5f * w) + glm::vec3(0.03f * static_cast<float>(t), 0.0f, 0.0f);
        if (!s.typeIds.empty()) s.typeIds[i] = base.typeIds[k];
        s.keys[i] = k + 3;
        s.radii[i] = 0.4f + 0.001f * static_cast<float>(k % 100);
        s.colours[i] = glm::u8vec4(k % 251, k % 241, k % 239, 255);
        s.attribute->values[i] = static_cast<float>(k) * 0.5f + static_cast<float>(t);
    }
    return s;
}

// What a particle is, by key, whatever order a set holds it in.
using ByKey = std::map<std::uint32_t, std::tuple<glm::vec3, int, float, glm::u8vec4, float>>;
ByKey byKey(const data::ParticleSet& s, const std::vector<std::uint32_t>& keys) {
    ByKey m;
    for (std::size_t i = 0; i < s.size(); ++i)
        m[keys[i]] = {s.positionOf(i), int(s.typeOf(i)), s.radiusOf(i), s.colours[i], s.attribute->values[i]};
    return m;
}

// Every sphere inside its block's and its cell's box: what keeps culling conservative.
void expectBoxesHoldTheSpheres(const data::ParticleSet& s, const data::CellGrid& g) {
    std::uint64_t covered = 0;
    for (const data::GridCell& cell : g.cells())
        for (std::uint64_t i = cell.begin; i < cell.begin + cell.count; ++i, ++covered) {
            const glm::vec3 p = s.positionOf(i);
            const float r = s.radiusOf(i);
            const data::BlockBox& b = g.blocks()[cell.firstBlock + (i - cell.begin) / data::kBlockParticles];
            ASSERT_TRUE(glm::all(glm::lessThanEqual(b.lo, p - r)) && glm::all(glm::greaterThanEqual(b.hi, p + r))) << "particle " << i << " outside its block";
            ASSERT_TRUE(cell.bounds.contains(glm::dvec3(p) + double(r)) && cell.bounds.contains(glm::dvec3(p) - double(r))) << "particle " << i << " outside its cell";
        }
    EXPECT_EQ(covered, s.size());
}

// Rows by key, as a kept layout's gather and a column read apart use them: dense keys through
// an index (with or without the scene's own), sparse ids through a sorted search, and nothing
// when the set's keys are not the scene's.
TEST(KeptLayout, RowsInOrderFindEachKeysRowDenseOrSparse) {
    for (const std::uint32_t scale : {1u, 100000u}) {  // ids 0..4, or up to 4e5 for 5 particles: too sparse for an index
        SCOPED_TRACE(scale);
        data::ParticleSet set, scene;
        const std::uint32_t fileOrder[5] = {3, 0, 4, 1, 2};
        for (std::uint32_t r = 0; r < 5; ++r) {
            set.positions.emplace_back(static_cast<float>(r), 0.0f, 0.0f);
            set.keys.push_back(fileOrder[r] * scale);
            scene.positions.emplace_back(0.0f);
            scene.keys.push_back(r * scale);
        }
        for (const bool index : {true, false}) {
            data::ParticleSet copy = scene;
            const auto keys = data::takeSceneKeys(copy, index);
            ASSERT_TRUE(keys);
            EXPECT_EQ(data::rowsInOrder(set, *keys, 2), (data::ParticleArray<std::uint32_t>{1, 3, 4, 0, 2}));
            data::ParticleSet other = set;
            other.keys[2] = 7u * scale + 1u;  // a particle the scene does not have
            EXPECT_TRUE(data::rowsInOrder(other, *keys, 2).empty());
        }
    }
}

TEST(KeptLayout, ANextTimestepKeepsTheLastOnesOrderWithItsOwnParticlesAndTightBoxes) {
    const data::ParticleSet base = data::generateSynthetic({"ablation", 40000, 3, 2.0});
    for (const data::PositionStorage storage : {data::PositionStorage::Float, data::PositionStorage::Quantized16}) {
        SCOPED_TRACE(data::positionStorageName(storage));
        data::PreparedFrame last = data::prepareFrame(trajectoryStep(base, 0), glm::ivec3(12), storage, 2);
        ASSERT_NE(last.keys, nullptr);
        EXPECT_EQ(last.grid.reuses(), 0u);
        for (int t = 1; t <= 3; ++t) {
            SCOPED_TRACE(testing::Message() << "timestep " << t);
            const data::ParticleSet file = trajectoryStep(base, t);
            const ByKey expected = byKey(file, std::vector<std::uint32_t>(file.keys.begin(), file.keys.end()));
            const data::FrameLayout like{last.keys, last.grid.layout()};
            data::PreparedFrame next = data::prepareFrame(data::ParticleSet(file), glm::ivec3(12), storage, 2, &like);
            ASSERT_EQ(next.grid.reuses(), static_cast<unsigned>(t)) << "gridded on the last timestep's layout";
            EXPECT_EQ(next.keys, last.keys) << "the same order: the last timestep's keys, shared";
            for (std::size_t c = 0; c < next.grid.cells().size(); ++c) {
                EXPECT_EQ(next.grid.cells()[c].begin, last.grid.cells()[c].begin);
                EXPECT_EQ(next.grid.cells()[c].count, last.grid.cells()[c].count);
            }
            const std::vector<std::uint32_t> keys(next.keys->keyOf.begin(), next.keys->keyOf.end());
            const ByKey got = byKey(next.set, keys);
            ASSERT_EQ(got.size(), expected.size());
            for (const auto& [k, e] : expected) {
                const auto& g = got.at(k);
                if (storage == data::PositionStorage::Float) EXPECT_EQ(std::get<0>(g), std::get<0>(e)) << "key " << k;
                else EXPECT_LE(glm::length(std::get<0>(g) - std::get<0>(e)), next.quantization.largestError * 1.001f + 1e-7f) << "key " << k;
                EXPECT_EQ(std::get<1>(g), std::get<1>(e));
                EXPECT_EQ(std::get<2>(g), std::get<2>(e));
                EXPECT_EQ(std::get<3>(g), std::get<3>(e));
                EXPECT_EQ(std::get<4>(g), std::get<4>(e));
            }
            expectBoxesHoldTheSpheres(next.set, next.grid);
            EXPECT_LE(next.grid.looseness(), data::kMaxLayoutLoosening * last.grid.layout().sortedLooseness);
            last = std::move(next);
        }
    }
}

TEST(KeptLayout, ATimestepIsSortedAfreshWhenItsKeysDifferOrTheLayoutIsUsedUpOrTooLoose) {
    const data::ParticleSet base = data::generateSynthetic({"random", 20000, 2, 2.0});
    const data::PreparedFrame first = data::prepareFrame(trajectoryStep(base, 0), glm::ivec3(10), data::PositionStorage::Float, 2);
    const data::FrameLayout like{first.keys, first.grid.layout()};
    auto expectSorted = [&](data::ParticleSet set, const char* why, const data::FrameLayout& layout) {
        SCOPED_TRACE(why);
        const std::size_t n = set.size();
        data::PreparedFrame fresh = data::prepareFrame(data::ParticleSet(set), glm::ivec3(10), data::PositionStorage::Float, 2);
        data::PreparedFrame p = data::prepareFrame(std::move(set), glm::ivec3(10), data::PositionStorage::Float, 2, &layout);
        EXPECT_EQ(p.grid.reuses(), 0u) << "sorted afresh";
        ASSERT_EQ(p.set.size(), n);
        expectBoxesHoldTheSpheres(p.set, p.grid);
        for (std::size_t c = 0; c < p.grid.cells().size(); ++c) EXPECT_EQ(p.grid.cells()[c].count, fresh.grid.cells()[c].count) << "sorted into its own grid";
        if (p.keys) {
            EXPECT_NE(p.keys, layout.keys);
        }
    };
    data::ParticleSet fewer = trajectoryStep(base, 1);
    fewer.truncateParticles(fewer.size() - 1);
    expectSorted(std::move(fewer), "a particle went", like);
    data::ParticleSet renamed = trajectoryStep(base, 1);
    renamed.keys[17] = 5'000'000;  // one id not in the last timestep (and past its index)
    expectSorted(std::move(renamed), "an id changed", like);
    data::ParticleSet twice = trajectoryStep(base, 1);
    twice.keys[5] = twice.keys[6];  // one id twice, another gone
    expectSorted(std::move(twice), "an id given twice", like);
    data::ParticleSet shuffled = trajectoryStep(base, 1);
    std::shuffle(shuffled.positions.begin(), shuffled.positions.end(), std::mt19937(3));  // every particle far from its last place
    expectSorted(std::move(shuffled), "the particles moved far", like);
    data::FrameLayout usedUp = like;
    usedUp.grid.reuses = data::kMaxLayoutReuses;
    expectSorted(trajectoryStep(base, 1), "the layout used up", usedUp);
    data::FrameLayout otherGrid = like;
    otherGrid.grid = data::prepareFrame(trajectoryStep(base, 0), glm::ivec3(9), data::PositionStorage::Float, 2).grid.layout();
    expectSorted(trajectoryStep(base, 1), "another resolution", otherGrid);
    data::FrameLayout noKeys = like;
    noKeys.keys = nullptr;
    expectSorted(trajectoryStep(base, 1), "a layout without keys", noKeys);
}

TEST(CellCulling, FrustumClassifiesBoxes) {
    protocol::Camera cam;
    cam.eye = {0, 0, 10};
    cam.target = {0, 0, 0};
    const view::Frustum f = view::makeFrustum(cam, 1.0, 1.0);
    EXPECT_EQ(view::classifyBox(f, {{-1, -1, -1}, {1, 1, 1}}), view::BoxClass::Testable);
    EXPECT_EQ(view::classifyBox(f, {{50, -1, -1}, {52, 1, 1}}), view::BoxClass::Outside);     // far to the right
    EXPECT_EQ(view::classifyBox(f, {{-1, -1, 20}, {1, 1, 30}}), view::BoxClass::Outside);     // behind the eye
    EXPECT_EQ(view::classifyBox(f, {{-1, -1, 5}, {1, 1, 11}}), view::BoxClass::NearOrInside);   // holds the eye
    EXPECT_EQ(view::classifyBox(f, {{-1, -1, 9.5}, {1, 1, 11}}), view::BoxClass::Outside);      // holds it, all before the near plane
    EXPECT_EQ(view::classifyBox(f, {{-1, -1, 8.5}, {1, 1, 9.5}}), view::BoxClass::NearOrInside); // crosses the near plane
    EXPECT_EQ(view::classifyBox(f, {{-1, -1, 9.2}, {1, 1, 9.5}}), view::BoxClass::Outside);   // between eye and near plane
    EXPECT_EQ(view::classifyBox(f, {}), view::BoxClass::Outside);
    // A box just touching the frustum's edge at depth 10: tan(15 deg) * 10 = 2.68.
    EXPECT_EQ(view::classifyBox(f, {{2.6, -0.1, -0.1}, {3.0, 0.1, 0.1}}), view::BoxClass::Testable);
    EXPECT_EQ(view::classifyBox(f, {{2.8, -0.1, -0.1}, {3.0, 0.1, 0.1}}), view::BoxClass::Outside);
}

TEST(CellCulling, OrderIsFrontToBackAndStable) {
    std::vector<protocol::Box3> boxes;
    for (int i = 0; i < 10; ++i) boxes.push_back({glm::dvec3(i * 2, 0, 0), glm::dvec3(i * 2 + 1, 1, 1)});
    boxes.push_back({glm::dvec3(4, 0, 0), glm::dvec3(5, 1, 1)});  // the same distance as box 2
    boxes.emplace_back();                                           // empty: last
    view::CellOrder order;
    order.update(boxes, {-5, 0.5, 0.5});
    EXPECT_EQ(order.order().front(), 0u);
    EXPECT_EQ(order.order()[2], 2u);
    EXPECT_EQ(order.order()[3], 10u) << "ties keep the previous order";
    EXPECT_EQ(order.order().back(), 11u);
    order.update(boxes, {30, 0.5, 0.5});
    EXPECT_EQ(order.order().front(), 9u);
    EXPECT_EQ(order.order().back(), 11u);
    const auto& o = order.order();
    for (std::size_t i = 1; i + 1 < o.size(); ++i)
        EXPECT_LE(view::distanceToBox({30, 0.5, 0.5}, boxes[o[i - 1]]), view::distanceToBox({30, 0.5, 0.5}, boxes[o[i]]));
}

} // namespace
} // namespace glyphcast
