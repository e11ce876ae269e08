#pragma once

#include "renderer/data/ParticleSource.h"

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

} // namespace glyphcast::test
