#pragma once

#include "renderer/data/ParticleSource.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace glyphcast::test {

// Opens `spec` and loads one frame, throwing the DataError on failure.
inline data::ParticleSet loadSet(const std::string& spec, std::size_t frame = 0, const data::LoadOptions& options = {}) {
    auto src = data::openSource(spec);
    if (auto* e = std::get_if<data::DataError>(&src)) throw *e;
    data::LoadOptions o = options;
    data::applySpecParams(data::parseDataSpec(spec), o, frame);
    auto set = data::loadFrame(*std::get<std::unique_ptr<data::ParticleSource>>(src), frame, o);
    if (auto* e = std::get_if<data::DataError>(&set)) throw *e;
    return std::get<data::ParticleSet>(std::move(set));
}

// The error text of loading `spec`, or "no error".
inline std::string loadError(const std::string& spec, std::size_t frame = 0, const data::LoadOptions& options = {}) {
    try {
        loadSet(spec, frame, options);
    } catch (const data::DataError& e) {
        return e.what();
    }
    return "no error";
}

// Loads `path` (colouring by `colourBy`, "" for none) on one parsing thread and on four, and checks the sets
// equal particle by particle: positions, types and their names, origin, the colour column and its
// range. Returns the one-thread set.
inline data::ParticleSet expectParallelEqualsOnePass(const std::string& path, const std::string& colourBy) {
    data::LoadOptions one, many;
    one.threads = 1;
    many.threads = 4;
    one.colourBy = many.colourBy = colourBy;
    one.keepKeys = many.keepKeys = true;
    data::ParticleSet a = loadSet(path, 0, one);
    const data::ParticleSet b = loadSet(path, 0, many);
    EXPECT_EQ(b.size(), a.size());
    EXPECT_EQ(b.skippedNonFinite, a.skippedNonFinite);
    EXPECT_EQ(b.origin, a.origin);
    EXPECT_EQ(b.types.size(), a.types.size());
    for (std::size_t t = 0; t < std::min(a.types.size(), b.types.size()); ++t) EXPECT_EQ(a.types[t].name, b.types[t].name);
    bool same = a.size() == b.size() && a.attribute.has_value() == b.attribute.has_value() && a.attribute.has_value() == !colourBy.empty();
    for (std::size_t i = 0; i < a.size() && same; ++i)
        same = a.positions[i] == b.positions[i] && a.typeOf(i) == b.typeOf(i) && (!a.attribute || a.attribute->values[i] == b.attribute->values[i]) &&
               a.keys[i] == b.keys[i];
    EXPECT_TRUE(same) << "every particle as one pass reads it";
    EXPECT_EQ(a.keys.size(), a.size()) << "ids, or places in the file";
    if (a.attribute && b.attribute) {
        EXPECT_EQ(a.attribute->min, b.attribute->min);
        EXPECT_EQ(a.attribute->max, b.attribute->max);
    }
    return a;
}

#ifdef GLYPHCAST_TRAJECTORY_WRITER
// A fixture whose suite shares the files tests/renderer/write_trajectories.py writes (with
// Debian's python3-h5py or python3-netcdf4) for one kind: write(kind) in SetUpTestSuite.
class WrittenTrajectories : public ::testing::Test {
protected:
    static void write(const char* kind) {
        dir_ = std::make_unique<TempDir>();
        const std::string cmd = std::string(GLYPHCAST_PYTHON " " GLYPHCAST_TRAJECTORY_WRITER " ") + kind + " " + dir_->path().string();
        ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    }
    static void clear() { dir_.reset(); }
    static const TempDir& dir() { return *dir_; }
    static std::string file(const std::string& name) { return dir_->file(name); }

private:
    static inline std::unique_ptr<TempDir> dir_;
};
#endif

// Opens `spec`, throwing the DataError on failure.
inline std::unique_ptr<data::ParticleSource> openOrThrow(const std::string& spec) {
    auto src = data::openSource(spec);
    if (auto* e = std::get_if<data::DataError>(&src)) throw *e;
    return std::move(std::get<std::unique_ptr<data::ParticleSource>>(src));
}

// Frame `frame` with keys and (where named) a colour column, throwing the DataError on failure.
inline data::ParticleSet loadKeyed(data::ParticleSource& s, std::size_t frame, const std::string& colourBy = "", unsigned threads = 0) {
    data::LoadOptions o;
    o.keepKeys = true;
    o.colourBy = colourBy;
    o.threads = threads;
    auto set = data::loadFrame(s, frame, o);
    if (auto* e = std::get_if<data::DataError>(&set)) throw *e;
    return std::get<data::ParticleSet>(std::move(set));
}

// Each particle of `a` against the particle of `text` with its key (a LAMMPS dump's id):
// positions and colours within 6 significant digits (what `dump custom` prints), the same type
// names.
inline void expectSameRun(const data::ParticleSet& a, const data::ParticleSet& text) {
    ASSERT_EQ(a.size(), text.size());
    ASSERT_EQ(a.keys.size(), a.size());
    std::map<std::uint32_t, std::size_t> byId;
    for (std::size_t i = 0; i < text.size(); ++i) byId[text.keys[i]] = i;
    double worst = 0, worstColour = 0;
    std::size_t typeMismatches = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        auto it = byId.find(a.keys[i]);
        ASSERT_NE(it, byId.end()) << "key " << a.keys[i];
        const std::size_t j = it->second;
        worst = std::max(worst, static_cast<double>(glm::length(a.positions[i] - text.positions[j]) / std::max(1.0f, glm::length(text.positions[j]))));
        if (a.attribute && text.attribute)
            worstColour = std::max(worstColour, std::abs(static_cast<double>(a.attribute->values[i] - text.attribute->values[j])) /
                                                    std::max(1e-3, std::abs(static_cast<double>(text.attribute->values[j]))));
        typeMismatches += a.types[a.typeOf(i)].name != text.types[text.typeOf(j)].name;
    }
    EXPECT_LT(worst, 1e-5);
    EXPECT_LT(worstColour, 1e-5);
    EXPECT_EQ(typeMismatches, 0u);
}

// Two threads loading frames [0, frames) of one source at once, as TimestepCache's loader
// threads do, each frame 5 times: every load is the one-thread load.
inline void expectConcurrentLoadsAgree(data::ParticleSource& src, std::size_t frames, const std::string& colourBy) {
    std::vector<data::ParticleSet> one;
    for (std::size_t f = 0; f < frames; ++f) one.push_back(loadKeyed(src, f, colourBy));
    std::atomic<int> differing{0};
    auto work = [&](std::size_t first) {
        for (int round = 0; round < 5; ++round)
            for (std::size_t k = 0; k < frames; ++k) {
                const std::size_t f = (first + k) % frames;
                const data::ParticleSet s = loadKeyed(src, f, colourBy);
                differing += s.positions != one[f].positions || s.keys != one[f].keys ||
                             (s.attribute && one[f].attribute && s.attribute->values != one[f].attribute->values);
            }
    };
    std::thread a(work, 0), b(work, frames / 2);
    a.join();
    b.join();
    EXPECT_EQ(differing.load(), 0);
}

} // namespace glyphcast::test
