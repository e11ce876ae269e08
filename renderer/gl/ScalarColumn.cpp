#include "renderer/gl/ScalarColumn.h"

#include <algorithm>
#include <atomic>
#include <stdexcept>

namespace glyphcast::gl {

namespace {
std::uint64_t nextColumnId() {
    static std::atomic<std::uint64_t> next{1};
    return next++;
}
} // namespace

ScalarColumn::ScalarColumn(std::string name, const data::ParticleArray<float>& values, float lo, float hi, std::shared_ptr<const void> order, Residency residency)
    : name_(std::move(name)), count_(values.size()), range_(lo, hi), order_(std::move(order)), id_(nextColumnId()) {
    if (residency == Residency::Host) {
        host_.assign(values.begin(), values.end());
        return;
    }
    constexpr std::size_t chunk = GpuParticles::kChunkParticles;
    for (std::size_t first = 0; first < count_; first += chunk) {
        const std::size_t n = std::min(chunk, count_ - first);
        chunks_.push_back(gl::makeBuffer(values.data() + first, static_cast<GLsizeiptr>(n * sizeof(float))));
    }
}

const float* ScalarColumn::hostValues() const {
    if (host_.empty() && count_ > 0) {
        host_.resize(count_);
        constexpr std::size_t chunk = GpuParticles::kChunkParticles;
        for (std::size_t k = 0; k < chunks_.size(); ++k) {
            const std::size_t n = std::min(chunk, count_ - k * chunk);
            glGetNamedBufferSubData(chunks_[k].id(), 0, static_cast<GLsizeiptr>(n * sizeof(float)), host_.data() + k * chunk);
        }
    }
    return host_.empty() ? nullptr : host_.data();
}

float ScalarColumn::valueAt(std::size_t i) const {
    if (i >= count_) throw std::out_of_range("particle " + std::to_string(i) + " of a column of " + std::to_string(count_));
    if (!host_.empty()) return host_[i];
    constexpr std::size_t chunk = GpuParticles::kChunkParticles;
    float v = 0;
    glGetNamedBufferSubData(chunks_[i / chunk].id(), static_cast<GLintptr>((i % chunk) * sizeof(float)), sizeof v, &v);
    return v;
}

} // namespace glyphcast::gl
