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
    : set_(std::move(set)), grid_(CellGrid::build(set_, gridResolution)), bounds_(set_.sphereBounds()), gpu_(set_),
      blockBoxes_(gl::makeBuffer(grid_.blocks().data(), static_cast<GLsizeiptr>(grid_.blocks().size() * sizeof(BlockBox)))), id_(nextSceneId()) {
    static_assert(sizeof(BlockBox) == 24, "block boxes go to the GPU as 6 tightly packed floats");
}

} // namespace glyphcast
