#pragma once

#include "renderer/data/LargeAllocator.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/GpuParticles.h"

#include <glm/vec2.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace glyphcast::gl {

// One scalar column of a scene's particles on the GPU, in the scene's (sorted) order, in chunks
// of GpuParticles::kChunkParticles as the scene's own arrays are, so a culling pass binds chunk k
// of both. A scene colours by any column without being rebuilt: the culling pass writes the
// value of each glyph's particle into its glyph word and the shading pass maps it
// (FrameSettings::column, docs/RENDERING.md). Render thread only (it owns GL buffers).
class ScalarColumn {
public:
    // `values` in the scene's order; `lo`, `hi` the finite range (what "auto" shows). `order`
    // names the order they are in (the scene's keys: a column gathered for one scene's order is
    // not another's).
    // With Residency::Host the values stay on the host (a copy), for the CPU renderer, and no
    // GPU buffer is made.
    ScalarColumn(std::string name, const data::ParticleArray<float>& values, float lo, float hi, std::shared_ptr<const void> order = {},
                 Residency residency = Residency::Gpu);
    ScalarColumn(const ScalarColumn&) = delete;
    ScalarColumn& operator=(const ScalarColumn&) = delete;

    const std::string& name() const { return name_; }
    std::size_t count() const { return count_; }
    glm::vec2 range() const { return range_; }
    const std::shared_ptr<const void>& order() const { return order_; }
    std::size_t chunkCount() const { return chunks_.size(); }
    GLuint buffer(std::size_t k) const { return k < chunks_.size() ? chunks_[k].id() : 0; }
    std::size_t gpuBytes() const { return chunks_.empty() ? 0 : count_ * sizeof(float); }
    std::size_t hostBytes() const { return host_.size() * sizeof(float); }
    // The values on the host: a Residency::Host column's, else read back from the GPU once and
    // kept (a GPU column drawn by the CPU renderer). Null for an empty column. Render thread only.
    const float* hostValues() const;
    std::uint64_t id() const { return id_; }  // unique per column object
    // Particle i's value, read back from the GPU or the host (a pick's).
    float valueAt(std::size_t i) const;

private:
    std::string name_;
    std::size_t count_;
    glm::vec2 range_;
    std::shared_ptr<const void> order_;
    std::vector<gl::Buffer> chunks_;
    mutable data::ParticleArray<float> host_;
    std::uint64_t id_;
};

} // namespace glyphcast::gl
