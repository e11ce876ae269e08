#include "renderer/gl/Scene.h"

#include <atomic>

namespace glyphcast {
namespace {

std::uint64_t nextSceneId() {
    static std::atomic<std::uint64_t> counter{0};
    return ++counter;
}

} // namespace

// Members initialise in declaration order: the grid sorts set_ before the GPU copy is made.
Scene::Scene(ParticleSet set, glm::ivec3 gridResolution)
    : set_(std::move(set)), grid_(CellGrid::build(set_, gridResolution)), bounds_(set_.sphereBounds()), gpu_(set_), id_(nextSceneId()) {}

} // namespace glyphcast
