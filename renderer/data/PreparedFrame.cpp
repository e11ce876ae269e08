#include "renderer/data/PreparedFrame.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace glyphcast::data {

void checkSceneSize(ParticleSet& set) {
    if (set.isQuantized()) throw std::invalid_argument("a scene is made from float positions (it quantizes them itself)");
    set.dropNonFinite();
    if (set.positions.size() > kMaxSceneParticles)
        throw std::length_error("a scene holds at most " + std::to_string(kMaxSceneParticles) + " particles, this one has " + std::to_string(set.positions.size()));
}

std::shared_ptr<const SceneKeys> takeSceneKeys(ParticleSet& set) {
    if (set.keys.empty()) return nullptr;
    auto keys = std::make_shared<SceneKeys>();
    keys->keyOf = std::move(set.keys);
    set.keys = {};
    std::uint32_t largest = 0;
    for (std::uint32_t k : keys->keyOf) largest = std::max(largest, k);
    if (largest > 4 * static_cast<std::uint64_t>(keys->keyOf.size()) + 1024) return nullptr;
    keys->slotOf.assign(static_cast<std::size_t>(largest) + 1, SceneKeys::kNoSlot);
    for (std::size_t i = 0; i < keys->keyOf.size(); ++i) keys->slotOf[keys->keyOf[i]] = static_cast<std::uint32_t>(i);
    return keys;
}

PreparedFrame prepareFrame(ParticleSet set, glm::ivec3 gridResolution, PositionStorage positions, unsigned threads) {
    checkSceneSize(set);
    PreparedFrame frame;
    frame.set = std::move(set);
    GridBuildOptions options;
    options.threads = threads;
    options.quantize = positions == PositionStorage::Quantized16 && frame.set.size() > 0;
    options.report = &frame.quantization;
    frame.grid = CellGrid::build(frame.set, gridResolution, options);
    frame.keys = takeSceneKeys(frame.set);
    return frame;
}

} // namespace glyphcast::data
