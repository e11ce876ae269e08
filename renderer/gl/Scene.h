#pragma once

#include "renderer/cpu/SphereTree.h"
#include "renderer/data/CellGrid.h"
#include "renderer/data/ParticleSet.h"
#include "renderer/data/PreparedFrame.h"
#include "renderer/data/Quantize.h"
#include "renderer/gl/GpuParticles.h"
#include "renderer/gl/ScalarColumn.h"

#include <cstdint>
#include <memory>

namespace glyphcast::gl {

// A particle set prepared for culled rendering: sorted into its grid (cell-contiguous, Morton
// inside cells), its positions quantized on the grid's blocks if asked, and resident on the GPU;
// or, for the CPU renderer (Residency::Host), held on the host only with the SphereTree it ray
// casts through. Render thread only (it owns GL buffers).
class Scene {
public:
    // `threads` builds the grid (0: the machine's hardware threads); the GPU copy is uploaded
    // from this thread as the grid's cells are finished (Host: the tree is built instead, on as
    // many threads). `indexKeys`: data::takeSceneKeys's.
    Scene(data::ParticleSet set, glm::ivec3 gridResolution = {15, 15, 15}, data::PositionStorage positions = data::PositionStorage::Float, unsigned threads = 0,
          bool indexKeys = true, Residency residency = Residency::Gpu);
    // A frame prepared off the render thread (data::prepareFrame): only the upload is left, or
    // for the host, the tree (built here when `tree` is null; a loader thread builds it first).
    explicit Scene(data::PreparedFrame frame, Residency residency = Residency::Gpu, std::shared_ptr<const cpu::SphereTree> tree = {});
    Scene(const Scene&) = delete;
    Scene& operator=(const Scene&) = delete;

    const data::ParticleSet& particles() const { return set_; }
    const data::CellGrid& grid() const { return grid_; }
    GpuParticles& gpu() { return gpu_; }
    const GpuParticles& gpu() const { return gpu_; }
    const protocol::Box3& bounds() const { return bounds_; }  // of the spheres, relative to origin()
    float maxRadius() const { return maxRadius_; }             // the largest sphere's (as loaded)
    float typicalRadius() const { return typicalRadius_; }     // ParticleSet::typicalRadius in the file's order, once
    const glm::dvec3& origin() const { return set_.origin; }  // world = origin + local
    GLuint blockBoxes() const { return blockBoxes_.id(); }  // grid().blocks(), 6 floats each
    // (first particle, first block) of each non-empty cell, in particle order: uvec2 each, for
    // finding a particle's block on the GPU.
    GLuint cellStarts() const { return cellStarts_.id(); }
    std::uint32_t cellStartCount() const { return cellStartCount_; }
    // The set's own scalar column (ParticleSet::attribute) on the GPU, or null: what
    // FrameSettings::colourByScalar colours by when no other column is given.
    const ScalarColumn* ownColumn() const { return ownColumn_.get(); }
    // Gives its own column away (its host values too): a cache holds columns apart from scenes.
    std::unique_ptr<ScalarColumn> releaseOwnColumn() {
        set_.attribute.reset();
        return std::move(ownColumn_);
    }
    // Resident GPU bytes: the particle arrays, its own column, the block boxes and the cell starts.
    std::size_t gpuBytes() const {
        if (residency_ == Residency::Host) return 0;
        return gpu_.gpuBytes() + (ownColumn_ ? ownColumn_->gpuBytes() : 0) + grid_.blocks().size() * sizeof(data::BlockBox) + cellStartCount_ * std::size_t{8};
    }
    // Host bytes, all of them: the particle arrays (with the lattices when quantized), the block
    // boxes, the cells, the keys and the CPU renderer's tree.
    std::size_t hostBytes() const {
        return set_.hostBytes() + grid_.blocks().size() * sizeof(data::BlockBox) + grid_.cells().size() * sizeof(data::GridCell) +
               (keys_ ? keys_->bytes() : 0) + (tree_ ? tree_->bytes() : 0) + (ownColumn_ ? ownColumn_->hostBytes() : 0);
    }
    // Its particles' keys (null: none kept): what a pick reports, and across a trajectory's
    // timesteps (when indexed) a view's owners of the last timestep seed this one's culling
    // through them (FrameRenderer).
    const std::shared_ptr<const data::SceneKeys>& keys() const { return keys_; }
    data::PositionStorage positionStorage() const { return set_.isQuantized() ? data::PositionStorage::Quantized16 : data::PositionStorage::Float; }
    // How far quantizing moved the centres (zeros for float positions).
    const data::QuantizeReport& quantization() const { return quantization_; }
    std::uint64_t id() const { return id_; }        // unique per Scene object
    Residency residency() const { return residency_; }
    // How long the constructor took to build the grid (with the GPU upload it overlaps, for a
    // GPU scene; 0 for a prepared frame, gridded before).
    double gridMs() const { return gridMs_; }
    // The CPU renderer's tree over the spheres (null for a GPU scene until asked for).
    const cpu::SphereTree* sphereTree() const { return tree_.get(); }
    // The same, built now (on `threads`) when the scene has none: a GPU scene drawn by the CPU
    // renderer (tests compare the engines on one scene).
    const cpu::SphereTree& ensureSphereTree(unsigned threads = 0);

private:
    void finishUpload();  // bounds, block boxes and cell starts, after the particles
    Residency residency_;
    double gridMs_ = 0.0;
    data::ParticleSet set_;
    GpuParticles gpu_;
    data::CellGrid grid_;
    data::QuantizeReport quantization_;
    std::shared_ptr<const data::SceneKeys> keys_;
    std::unique_ptr<ScalarColumn> ownColumn_;
    std::shared_ptr<const cpu::SphereTree> tree_;
    protocol::Box3 bounds_;
    float maxRadius_ = 0.0f, typicalRadius_ = 1.0f;
    gl::Buffer blockBoxes_, cellStarts_;
    std::uint32_t cellStartCount_ = 0;
    std::uint64_t id_;
};

} // namespace glyphcast::gl