#include "renderer/data/PreparedFrame.h"

#include <stdexcept>
#include <string>

namespace glyphcast::data {

void checkSceneSize(ParticleSet& set) {
    if (set.isQuantized()) throw std::invalid_argument("a scene is made from float positions (it quantizes them itself)");
    set.dropNonFinite();
    if (set.positions.size() > kMaxSceneParticles)
        throw std::length_error("a scene holds at most " + std::to_string(kMaxSceneParticles) + " particles, this one has " + std::to_string(set.positions.size()));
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
    return frame;
}

} // namespace glyphcast::data
