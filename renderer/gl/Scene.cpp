#include "renderer/gl/Scene.h"

#include "renderer/gl/GlError.h"

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

namespace glyphcast::gl {
namespace {

data::ParticleSet checkedSize(data::ParticleSet set) {
    try {
        data::checkSceneSize(set);
    } catch (const std::logic_error& e) {
        throw GlError(e.what());
    }
    return set;
}

std::uint64_t nextSceneId() {
    static std::atomic<std::uint64_t> counter{0};
    return ++counter;
}

} // namespace

// The grid sorts (and, for 16-bit, quantizes) set_ in place, and each run of finished cells is
// uploaded while the other threads finish the next ones; then the lattices, bounds and boxes.
Scene::Scene(data::ParticleSet set, glm::ivec3 gridResolution, data::PositionStorage positions, unsigned threads, bool indexKeys, Residency residency)
    : residency_(residency), set_(checkedSize(std::move(set))), gpu_(set_, set_.size() > 0 ? positions : data::PositionStorage::Float), id_(nextSceneId()) {
    typicalRadius_ = set_.typicalRadius();  // in the file's order, before the grid sorts the set
    data::GridBuildOptions options;
    options.threads = threads;
    options.quantize = positions == data::PositionStorage::Quantized16 && set_.size() > 0;
    options.report = &quantization_;
    if (residency_ == Residency::Gpu) options.finished = [this](std::uint64_t begin, std::uint64_t end) { gpu_.update(set_, begin, end - begin); };
    const auto start = std::chrono::steady_clock::now();
    grid_ = data::CellGrid::build(set_, gridResolution, options);
    if (residency_ == Residency::Gpu) gpu_.finish(set_);
    gridMs_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    keys_ = data::takeSceneKeys(set_, indexKeys);
    if (residency_ == Residency::Host) tree_ = std::make_shared<const cpu::SphereTree>(cpu::SphereTree::build(set_, grid_, threads));
    finishUpload();
}

namespace {
// A prepared frame's GPU copy, or (for the host) none: the arrays stay where they are.
GpuParticles gpuCopy(const data::ParticleSet& set, Residency residency) {
    return residency == Residency::Gpu ? GpuParticles(set) : GpuParticles(set, set.isQuantized() ? data::PositionStorage::Quantized16 : data::PositionStorage::Float);
}
} // namespace

Scene::Scene(data::PreparedFrame frame, Residency residency, std::shared_ptr<const cpu::SphereTree> tree)
    : residency_(residency), set_(std::move(frame.set)), gpu_(gpuCopy(set_, residency)), grid_(std::move(frame.grid)), quantization_(frame.quantization),
      keys_(std::move(frame.keys)), tree_(std::move(tree)), typicalRadius_(frame.typicalRadius), id_(nextSceneId()) {
    if (residency_ == Residency::Host && !tree_) tree_ = std::make_shared<const cpu::SphereTree>(cpu::SphereTree::build(set_, grid_));
    finishUpload();
}

const cpu::SphereTree& Scene::ensureSphereTree(unsigned threads) {
    if (!tree_) tree_ = std::make_shared<const cpu::SphereTree>(cpu::SphereTree::build(set_, grid_, threads));
    return *tree_;
}

void Scene::finishUpload() {
    // As set_.localSphereBounds(), without a pass over the set when radii are per type.
    maxRadius_ = set_.maxRadius();
    bounds_ = set_.radii.empty() ? (grid_.centreBounds().empty() ? protocol::Box3{} : grid_.centreBounds().inflated(set_.maxRadius())) : set_.localSphereBounds();
    if (residency_ == Residency::Host) {  // the CPU renderer reads the host's arrays and the tree
        if (set_.attribute && !set_.attribute->values.empty())
            ownColumn_ = std::make_unique<ScalarColumn>(set_.attribute->name, set_.attribute->values, set_.attribute->min, set_.attribute->max, keys_,
                                                        Residency::Host);
        return;
    }
    blockBoxes_ = gl::makeBuffer(grid_.blocks().data(), static_cast<GLsizeiptr>(grid_.blocks().size() * sizeof(data::BlockBox)));
    static_assert(sizeof(data::BlockBox) == 24, "block boxes go to the GPU as 6 tightly packed floats");
    // Cells are in index order and so in particle order (the grid sorted them so).
    std::vector<std::uint32_t> starts;
    for (const data::GridCell& c : grid_.cells())
        if (c.count) starts.insert(starts.end(), {static_cast<std::uint32_t>(c.begin), static_cast<std::uint32_t>(c.firstBlock)});
    if (starts.empty()) starts = {0, 0};
    cellStartCount_ = static_cast<std::uint32_t>(starts.size() / 2);
    cellStarts_ = gl::makeBuffer(starts.data(), static_cast<GLsizeiptr>(starts.size() * sizeof(std::uint32_t)));
    if (set_.attribute && !set_.attribute->values.empty())
        ownColumn_ = std::make_unique<ScalarColumn>(set_.attribute->name, set_.attribute->values, set_.attribute->min, set_.attribute->max, keys_);
}

} // namespace glyphcast::gl