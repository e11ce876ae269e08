#pragma once

#include "renderer/data/ParticleSource.h"

#include <string>

namespace glyphcast::test {

// Opens `spec` and loads one frame, throwing the DataError on failure.
inline ParticleSet loadSet(const std::string& spec, std::size_t frame = 0, const LoadOptions& options = {}) {
    auto src = openSource(spec);
    if (auto* e = std::get_if<DataError>(&src)) throw *e;
    LoadOptions o = options;
    applySpecParams(parseDataSpec(spec), o, frame);
    auto set = loadFrame(*std::get<std::unique_ptr<ParticleSource>>(src), frame, o);
    if (auto* e = std::get_if<DataError>(&set)) throw *e;
    return std::get<ParticleSet>(std::move(set));
}

// The error text of loading `spec`, or "no error".
inline std::string loadError(const std::string& spec, std::size_t frame = 0, const LoadOptions& options = {}) {
    try {
        loadSet(spec, frame, options);
    } catch (const DataError& e) {
        return e.what();
    }
    return "no error";
}

} // namespace glyphcast::test
