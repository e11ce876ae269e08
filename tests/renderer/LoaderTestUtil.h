#pragma once

#include "renderer/data/ParticleSource.h"

#include <gtest/gtest.h>

#include <string>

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
    data::ParticleSet a = loadSet(path, 0, one);
    const data::ParticleSet b = loadSet(path, 0, many);
    EXPECT_EQ(b.size(), a.size());
    EXPECT_EQ(b.skippedNonFinite, a.skippedNonFinite);
    EXPECT_EQ(b.origin, a.origin);
    EXPECT_EQ(b.types.size(), a.types.size());
    for (std::size_t t = 0; t < std::min(a.types.size(), b.types.size()); ++t) EXPECT_EQ(a.types[t].name, b.types[t].name);
    bool same = a.size() == b.size() && a.attribute.has_value() == b.attribute.has_value() && a.attribute.has_value() == !colourBy.empty();
    for (std::size_t i = 0; i < a.size() && same; ++i)
        same = a.positions[i] == b.positions[i] && a.typeOf(i) == b.typeOf(i) && (!a.attribute || a.attribute->values[i] == b.attribute->values[i]);
    EXPECT_TRUE(same) << "every particle as one pass reads it";
    if (a.attribute && b.attribute) {
        EXPECT_EQ(a.attribute->min, b.attribute->min);
        EXPECT_EQ(a.attribute->max, b.attribute->max);
    }
    return a;
}

} // namespace glyphcast::test
