#include "renderer/data/Mmpld.h"
#include "renderer/data/ParticleSource.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

namespace glyphcast {
namespace {

using namespace data::mmpld;

template <class T>
void put(std::vector<std::uint8_t>& out, const T& v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), p, p + sizeof v);
}

// A list of `n` particles at (i, 2i, 3i) with per-particle radius 0.1 + 0.01 i and colour
// channel value i / n, in the given vertex and colour types.
List makeList(VertexType vt, ColourType ct, std::uint32_t n) {
    List l;
    l.vertexType = vt;
    l.colourType = ct;
    l.globalRadius = 0.5f;
    l.globalColour = {10, 20, 30, 255};
    l.intensityMin = 0.0f;
    l.intensityMax = static_cast<float>(n);
    l.count = n;
    for (std::uint32_t i = 0; i < n; ++i) {
        const float x = static_cast<float>(i), y = 2.0f * x, z = 3.0f * x;
        switch (vt) {
        case VertexType::FloatXyz: put(l.data, glm::vec3(x, y, z)); break;
        case VertexType::FloatXyzr: put(l.data, glm::vec4(x, y, z, 0.1f + 0.01f * x)); break;
        case VertexType::ShortXyz: put(l.data, glm::u16vec3(i, 2 * i, 3 * i)); break;
        case VertexType::DoubleXyz: put(l.data, glm::dvec3(x, y, z)); break;
        case VertexType::None: break;
        }
        const float c = static_cast<float>(i) / static_cast<float>(n);
        switch (ct) {
        case ColourType::None: break;
        case ColourType::Rgb8: put(l.data, glm::u8vec3(static_cast<std::uint8_t>(i), 0, 255)); break;
        case ColourType::Rgba8: put(l.data, glm::u8vec4(static_cast<std::uint8_t>(i), 0, 255, 128)); break;
        case ColourType::FloatI: put(l.data, x); break;
        case ColourType::FloatRgb: put(l.data, glm::vec3(c, 0, 1)); break;
        case ColourType::FloatRgba: put(l.data, glm::vec4(c, 0, 1, 0.5f)); break;
        case ColourType::UShortRgba: put(l.data, glm::u16vec4(static_cast<std::uint16_t>(i << 8), 0, 65535, 32768)); break;
        case ColourType::DoubleI: put(l.data, static_cast<double>(x)); break;
        }
    }
    return l;
}

data::ParticleSet load(const std::string& path, std::size_t frame = 0, const data::LoadOptions& options = {}) {
    auto src = data::openSource(path);
    if (auto* e = std::get_if<data::DataError>(&src)) throw *e;
    auto set = data::loadFrame(*std::get<std::unique_ptr<data::ParticleSource>>(src), frame, options);
    if (auto* e = std::get_if<data::DataError>(&set)) throw *e;
    return std::get<data::ParticleSet>(std::move(set));
}

std::string loadError(const std::string& path, std::size_t frame = 0) {
    try {
        load(path, frame);
    } catch (const data::DataError& e) {
        return e.what();
    }
    return "no error";
}

TEST(Mmpld, EveryVertexAndColourTypeInEveryVersionRoundTrips) {
    test::TempDir dir;
    const VertexType vts[] = {VertexType::FloatXyz, VertexType::FloatXyzr, VertexType::ShortXyz, VertexType::DoubleXyz};
    const ColourType cts[] = {ColourType::None, ColourType::Rgb8, ColourType::Rgba8, ColourType::FloatI,
                              ColourType::FloatRgb, ColourType::FloatRgba, ColourType::UShortRgba, ColourType::DoubleI};
    for (std::uint16_t version : {100, 101, 102, 103})
        for (data::mmpld::VertexType vt : vts)
            for (data::mmpld::ColourType ct : cts) {
                const std::string path = dir.file("t.mmpld");
                write(path, {Frame{1.5f, {makeList(vt, ct, 50)}}}, WriteOptions{version, true, true});
                data::LoadOptions opts;
                const bool intensity = ct == ColourType::FloatI || ct == ColourType::DoubleI;
                if (intensity) opts.colourBy = "intensity";
                const data::ParticleSet s = load(path, 0, opts);
                SCOPED_TRACE(testing::Message() << "version " << version << " vertex " << int(vt) << " colour " << int(ct));
                ASSERT_EQ(s.size(), 50u);
                EXPECT_EQ(s.positions[7], glm::vec3(7, 14, 21));
                if (vt == VertexType::FloatXyzr) {
                    ASSERT_EQ(s.radii.size(), 50u);
                    EXPECT_FLOAT_EQ(s.radii[7], 0.17f);
                } else {
                    EXPECT_TRUE(s.radii.empty());
                    EXPECT_FLOAT_EQ(s.types[0].radius, 0.5f);
                }
                if (ct == ColourType::None) {
                    EXPECT_TRUE(s.colours.empty());
                    EXPECT_EQ(s.types[0].colour, glm::u8vec4(10, 20, 30, 255));
                } else if (intensity) {
                    ASSERT_TRUE(s.attribute);
                    EXPECT_FLOAT_EQ(s.attribute->values[7], 7.0f);
                    EXPECT_FLOAT_EQ(s.attribute->max, 50.0f);
                } else {
                    ASSERT_EQ(s.colours.size(), 50u);
                    EXPECT_EQ(s.colours[7].b, 255);
                    const bool floats = ct == ColourType::FloatRgb || ct == ColourType::FloatRgba;
                    EXPECT_EQ(s.colours[7].r, floats ? std::lround(7.0 / 50.0 * 255.0) : 7);
                }
            }
}

TEST(Mmpld, ManyListsBecomeTypesAndManyFramesLoadOnDemand) {
    test::TempDir dir;
    const std::string path = dir.file("multi.mmpld");
    std::vector<data::mmpld::Frame> frames;
    for (int f = 0; f < 5; ++f) {
        data::mmpld::Frame fr;
        fr.timestamp = static_cast<float>(f);
        fr.lists.push_back(makeList(VertexType::FloatXyz, ColourType::None, 10 + static_cast<std::uint32_t>(f)));
        data::mmpld::List second = makeList(VertexType::FloatXyz, ColourType::None, 3);
        second.globalRadius = 2.0f;
        second.globalColour = {200, 100, 50, 255};
        fr.lists.push_back(second);
        frames.push_back(fr);
    }
    write(path, frames);
    auto src = std::get<std::unique_ptr<data::ParticleSource>>(data::openSource(path));
    EXPECT_EQ(src->format(), "mmpld");
    ASSERT_EQ(src->frameCount(), 5u);
    const data::ParticleSet s = std::get<data::ParticleSet>(data::loadFrame(*src, 3, {}));
    EXPECT_EQ(s.size(), 13u + 3u);
    ASSERT_EQ(s.types.size(), 2u);
    EXPECT_FLOAT_EQ(s.types[1].radius, 2.0f);
    EXPECT_EQ(s.typeIds.size(), 16u);
    EXPECT_EQ(s.typeOf(15), 1u);
    EXPECT_DOUBLE_EQ(s.bytesPerParticle(), 13.0);
    auto missing = data::loadFrame(*src, 5, {});
    ASSERT_TRUE(std::holds_alternative<data::DataError>(missing));
    EXPECT_NE(std::string(std::get<data::DataError>(missing).what()).find("frame 5 does not exist"), std::string::npos);
}

TEST(Mmpld, Version13WithoutTimestampsIsDetectedFromTheSeekTable) {
    test::TempDir dir;
    const std::string path = dir.file("old.mmpld");
    write(path, {data::mmpld::Frame{0, {makeList(data::mmpld::VertexType::FloatXyz, data::mmpld::ColourType::Rgba8, 20)}}, data::mmpld::Frame{0, {makeList(VertexType::FloatXyz, ColourType::Rgba8, 30)}}},
          WriteOptions{103, false, true});
    EXPECT_EQ(load(path, 1).size(), 30u);
    EXPECT_EQ(load(path, 1).positions[29], glm::vec3(29, 58, 87));
}

TEST(Mmpld, SeekTableWithoutEndOffset) {
    test::TempDir dir;
    const std::string path = dir.file("short-table.mmpld");
    write(path, {data::mmpld::Frame{0, {makeList(data::mmpld::VertexType::FloatXyz, data::mmpld::ColourType::None, 4)}}, data::mmpld::Frame{0, {makeList(VertexType::FloatXyz, ColourType::None, 6)}}},
          WriteOptions{102, true, false});
    EXPECT_EQ(load(path, 0).size(), 4u);
    EXPECT_EQ(load(path, 1).size(), 6u);
}

TEST(Mmpld, Version11ClusterInfoIsSkipped) {
    test::TempDir dir;
    const std::string path = dir.file("clusters.mmpld");
    write(path, {data::mmpld::Frame{0, {makeList(VertexType::FloatXyz, ColourType::None, 5)}}}, WriteOptions{101, false, true});
    // Append a cluster info block (uint32 count, uint64 bytes, bytes) and fix the end offset.
    std::vector<std::uint8_t> bytes;
    {
        std::ifstream in(path, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    put(bytes, std::uint32_t{2});
    put(bytes, std::uint64_t{8});
    put(bytes, std::uint64_t{0x0102030405060708});
    const std::uint64_t end = bytes.size();
    std::memcpy(bytes.data() + 60 + 8, &end, 8);
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    EXPECT_EQ(load(path).size(), 5u);
}

TEST(Mmpld, NonFiniteParticlesAreSkippedAndCounted) {
    test::TempDir dir;
    data::mmpld::List l = makeList(VertexType::FloatXyz, ColourType::None, 10);
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    std::memcpy(l.data.data() + 12 * 2, &nan, 4);
    std::memcpy(l.data.data() + 12 * 5 + 8, &inf, 4);
    write(dir.file("nan.mmpld"), {data::mmpld::Frame{0, {l}}});
    const data::ParticleSet s = load(dir.file("nan.mmpld"));
    EXPECT_EQ(s.size(), 8u);
    EXPECT_EQ(s.skippedNonFinite, 2u);
    // Keys (what a pick reports): places in the frame over its lists, skipped particles counted.
    write(dir.file("two.mmpld"), {data::mmpld::Frame{0, {l, makeList(VertexType::FloatXyz, ColourType::None, 3)}}});
    data::LoadOptions keyed;
    keyed.keepKeys = true;
    const data::ParticleSet k = load(dir.file("two.mmpld"), 0, keyed);
    EXPECT_EQ(k.keys, (data::ParticleArray<std::uint32_t>{0, 1, 3, 4, 6, 7, 8, 9, 10, 11, 12}));
    EXPECT_FALSE(k.keysAreIds);
}

TEST(Mmpld, FromParticlesRoundTrip) {
    test::TempDir dir;
    data::ParticleSet s;
    s.positions = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
    s.types = {{"a", 0.5f, {1, 2, 3, 255}}, {"b", 1.5f, {4, 5, 6, 255}}};
    s.typeIds = {0, 1, 0};
    write(dir.file("p.mmpld"), {data::mmpld::frameFromParticles(s)});
    const data::ParticleSet r = load(dir.file("p.mmpld"));
    ASSERT_EQ(r.size(), 3u);
    ASSERT_EQ(r.types.size(), 2u);
    EXPECT_FLOAT_EQ(r.types[1].radius, 1.5f);
    EXPECT_EQ(r.types[1].colour, glm::u8vec4(4, 5, 6, 255));
    // Lists are written per type: type 0's two particles first.
    EXPECT_EQ(r.positions[1], glm::vec3(7, 8, 9));
    EXPECT_EQ(r.positions[2], glm::vec3(4, 5, 6));
}

class MmpldBadFile : public ::testing::Test {
protected:
    std::vector<std::uint8_t> valid() {
        write(dir.file("good.mmpld"), {data::mmpld::Frame{0, {makeList(VertexType::FloatXyz, ColourType::None, 10)}}});
        std::ifstream in(dir.file("good.mmpld"), std::ios::binary);
        return {std::istreambuf_iterator<char>(in), {}};
    }
    std::string save(const std::vector<std::uint8_t>& b) {
        const std::string p = dir.file("bad.mmpld");
        std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
        return p;
    }
    test::TempDir dir;
};

TEST_F(MmpldBadFile, Catalogue) {
    // Layout of valid(): header 60 B, seek table 2 x 8 B (76), frame: timestamp (76), list
    // count (80), vertex type (84), colour type (85), radius (86), colour (90), count (94),
    // list bounds (102), data (126..246).
    auto expectError = [&](std::vector<std::uint8_t> b, const char* what) {
        const std::string msg = loadError(save(b));
        EXPECT_NE(msg.find(what), std::string::npos) << "got: " << msg;
        EXPECT_NE(msg.find("bad.mmpld"), std::string::npos) << msg;
    };
    const auto good = valid();
    ASSERT_EQ(good.size(), 246u);
    expectError({good.begin(), good.begin() + 30}, "shorter than the 60-byte MMPLD header");
    auto b = good;
    b[6] = 99;
    b[7] = 1;
    expectError(b, "unsupported MMPLD version");
    b = good;
    std::uint32_t frames = 0xffffffff;
    std::memcpy(b.data() + 8, &frames, 4);
    expectError(b, "cannot hold their seek table");
    frames = 0;
    std::memcpy(b.data() + 8, &frames, 4);
    expectError(b, "file has no frames");
    b = good;
    std::uint64_t off = 1'000'000;
    std::memcpy(b.data() + 68, &off, 8);
    expectError(b, "past the end of the file");
    b = good;
    std::uint32_t lists = 100000;
    std::memcpy(b.data() + 80, &lists, 4);
    expectError(b, "at most 256 supported");
    b = good;
    b[84] = 9;
    expectError(b, "unknown vertex type 9");
    b = good;
    b[85] = 42;
    expectError(b, "unknown colour type 42");
    b = good;
    std::uint64_t count = 1ull << 40;
    std::memcpy(b.data() + 94, &count, 8);
    expectError(b, "claims 1099511627776 particles but only");
    b = good;
    b.resize(200);  // truncated data: the seek table now points past the end
    expectError(b, "past the end of the file");
    b = good;
    count = 9;  // fewer particles than the frame holds: sizes disagree with the seek table
    std::memcpy(b.data() + 94, &count, 8);
    expectError(b, "seek table gives");
    expectError({'M', 'M', 'P', 'L', 'X', 0, 103, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                "bad magic");
}

} // namespace
} // namespace glyphcast
