#include "server/service/SceneCache.h"

#include "renderer/gl/Scene.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>

namespace glyphcast::service {

SceneCache::SceneCache(const std::vector<DatasetSpec>& datasets, SceneCacheConfig config) : datasets_(datasets), config_(std::move(config)) {
    for (std::size_t d = 0; d < datasets_.size(); ++d) {
        const DatasetSpec& spec = datasets_[d];
        auto opened = data::openSource(spec.spec);
        if (auto* e = std::get_if<data::DataError>(&opened)) throw std::runtime_error("data set \"" + spec.name + "\": " + e->what());
        sources_.push_back(std::move(std::get<std::unique_ptr<data::ParticleSource>>(opened)));
        data::LoadOptions options;
        std::size_t frame = 0;
        data::applySpecParams(data::parseDataSpec(spec.spec), options, frame);
        options_.push_back(std::move(options));
        const auto t0 = std::chrono::steady_clock::now();
        data::ParticleSet set;
        try {
            set = loadSet(d, frame, "", true);
        } catch (const std::runtime_error& e) {
            throw std::runtime_error("data set \"" + spec.name + "\": " + e.what());
        }
        if (set.size() == 0) throw std::runtime_error("data set \"" + spec.name + "\" holds no particles");
        protocol::DatasetInfo info;
        info.name = spec.name;
        info.source = spec.spec;
        info.particles = set.size();
        info.timesteps = sources_.back()->frameCount();
        info.bounds = set.sphereBounds();
        info.colourBy = sources_.back()->attributeNames();
        std::unique_ptr<gl::Scene> scene = makeScene(std::move(set));
        char line[256];
        std::snprintf(line, sizeof line, "loaded %s: %llu particles, %.1f MB on the GPU, in %.1f s", spec.name.c_str(),
                      static_cast<unsigned long long>(info.particles), static_cast<double>(scene->gpuBytes()) / 1e6,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        if (config_.log) config_.log(line);
        scenes_.push_back({{d, frame, ""}, std::move(scene)});
        infos_.push_back(std::move(info));
    }
}

SceneCache::~SceneCache() = default;

data::ParticleSet SceneCache::loadSet(std::size_t dataset, std::size_t frame, const std::string& colourBy, bool logProgress) {
    const DatasetSpec& spec = datasets_[dataset];
    data::LoadOptions options = options_[dataset];
    options.colourBy = colourBy;
    int lastPercent = -1;
    if (logProgress && config_.log)
        options.progress = [&](std::uint64_t done, std::uint64_t total) {
            const int percent = static_cast<int>(100.0 * static_cast<double>(done) / static_cast<double>(std::max<std::uint64_t>(total, 1)));
            if (percent / 10 != lastPercent / 10) config_.log("loading " + spec.name + ": " + std::to_string(percent) + "%");
            lastPercent = percent;
        };
    auto loaded = data::loadFrame(*sources_[dataset], frame, options);
    if (auto* e = std::get_if<data::DataError>(&loaded)) throw std::runtime_error(e->what());
    return std::move(std::get<data::ParticleSet>(loaded));
}

std::unique_ptr<gl::Scene> SceneCache::makeScene(data::ParticleSet set) const {
    const glm::ivec3 grid = config_.grid.resolve(set.centreBounds());
    return std::make_unique<gl::Scene>(std::move(set), grid, config_.positions);
}

gl::Scene& SceneCache::get(std::size_t dataset, std::uint64_t timestep, const std::string& colourBy) {
    const Key key{dataset, timestep, colourBy};
    auto cached = std::find_if(scenes_.begin(), scenes_.end(), [&](const Cached& c) { return c.key == key; });
    if (cached == scenes_.end()) {
        std::unique_ptr<gl::Scene> scene = makeScene(loadSet(dataset, static_cast<std::size_t>(timestep), colourBy, false));
        while (scenes_.size() >= std::max<std::size_t>(config_.capacity, 1)) scenes_.pop_back();
        scenes_.push_front({key, std::move(scene)});
    } else if (cached != scenes_.begin()) {
        scenes_.splice(scenes_.begin(), scenes_, cached);
    }
    return *scenes_.front().scene;
}

std::uint64_t SceneCache::gpuBytes() const {
    std::uint64_t bytes = 0;
    for (const Cached& c : scenes_) bytes += c.scene->gpuBytes();
    return bytes;
}

void SceneCache::clear() { scenes_.clear(); }

} // namespace glyphcast::service