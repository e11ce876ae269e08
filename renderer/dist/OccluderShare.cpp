#include "renderer/dist/OccluderShare.h"

#include <algorithm>
#include <chrono>

namespace glyphcast::dist {

OccluderShare::OccluderShare(MPI_Comm comm, int tile) : comm_(comm), tile_(std::max(1, tile)) {}

void OccluderShare::exchange(gl::GBuffer& target) {
    const auto start = std::chrono::steady_clock::now();
    gl::GBufferLayers l = target.readLayers(false);
    const int w = l.width, h = l.height;
    const int tw = (w + tile_ - 1) / tile_, th = (h + tile_ - 1) / tile_;
    // Reversed depth: larger is nearer, 0 the background. A tile's farthest, then the nearest
    // of those over the ranks.
    tiles_.assign(static_cast<std::size_t>(tw) * static_cast<std::size_t>(th), 1.0f);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
            float& t = tiles_[static_cast<std::size_t>(y / tile_) * static_cast<std::size_t>(tw) + static_cast<std::size_t>(x / tile_)];
            t = std::min(t, l.ids[i] != 0 ? l.depth[i] : 0.0f);
        }
    MPI_Allreduce(MPI_IN_PLACE, tiles_.data(), static_cast<int>(tiles_.size()), MPI_FLOAT, MPI_MAX, comm_);
    bytes_ = tiles_.size() * sizeof(float);
    taken_ = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
            const float other = tiles_[static_cast<std::size_t>(y / tile_) * static_cast<std::size_t>(tw) + static_cast<std::size_t>(x / tile_)];
            const float own = l.ids[i] != 0 ? l.depth[i] : 0.0f;
            if (!(other > own)) continue;
            l.words[i] = l.nDotV[i] = l.ids[i] = 0;
            l.depth[i] = other;
            ++taken_;
        }
    if (taken_) target.writeLayers(l);
    lastMs_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

} // namespace glyphcast::dist
