#pragma once

// The data sets a server holds: their sources, and the scenes made of them (a timestep with a
// colouring), loaded when first asked for and evicted least recently used first. Render thread
// only (scenes are GL objects).

#include "protocol/Messages.h"
#include "renderer/data/CellGrid.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/data/Quantize.h"

#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <string>
#include <vector>

namespace glyphcast::gl {
class Scene;
}

namespace glyphcast::service {

struct DatasetSpec {
    std::string name;  // what clients call it
    std::string spec;  // a file or synthetic:... (see glyphcast-render --help)
};

struct SceneCacheConfig {
    std::size_t capacity = 2;  // scenes held at once
    data::GridSpec grid;
    data::PositionStorage positions = data::PositionStorage::Float;
    std::function<void(const std::string&)> log;  // load progress
};

class SceneCache {
public:
    // Opens every data set and loads its first frame (the spec's frame=, else 0) as a scene.
    // Throws std::runtime_error naming the data set that failed.
    SceneCache(const std::vector<DatasetSpec>& datasets, SceneCacheConfig config);
    ~SceneCache();

    // What clients are told about each data set, in the order given.
    const std::vector<protocol::DatasetInfo>& infos() const { return infos_; }

    // The scene of (data set, timestep, colouring), loaded when missing. Throws
    // std::runtime_error when it does not load.
    gl::Scene& get(std::size_t dataset, std::uint64_t timestep, const std::string& colourBy);

    std::uint64_t gpuBytes() const;
    void clear();  // every scene (before the GL context goes)

private:
    struct Key {
        std::size_t dataset;
        std::uint64_t timestep;
        std::string colourBy;
        bool operator==(const Key&) const = default;
    };
    struct Cached {
        Key key;
        std::unique_ptr<gl::Scene> scene;
    };
    // The one way a timestep is loaded: with the spec's parameters and `colourBy`.
    data::ParticleSet loadSet(std::size_t dataset, std::size_t frame, const std::string& colourBy, bool logProgress);
    std::unique_ptr<gl::Scene> makeScene(data::ParticleSet set) const;

    std::vector<DatasetSpec> datasets_;
    SceneCacheConfig config_;
    std::vector<std::unique_ptr<data::ParticleSource>> sources_;
    std::vector<data::LoadOptions> options_;  // from each spec's parameters, parsed once
    std::vector<protocol::DatasetInfo> infos_;
    std::list<Cached> scenes_;  // most recently used first
};

} // namespace glyphcast::service