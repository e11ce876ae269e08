#include "renderer/dist/OccluderShare.h"

#include <algorithm>
#include <chrono>

namespace glyphcast::dist {

OccluderShare::OccluderShare(MPI_Comm comm, int tile) : comm_(comm), tile_(std::max(1, tile)) {}

void OccluderShare::exchange(gl::GBuffer& target) {
    const auto start = std::chrono::steady_clock::now();
    std::vector<float> tiles = tiles_.reduce(target, tile_);
    // Reversed depth, larger is nearer: the nearest of the ranks' farthest depths.
    MPI_Allreduce(MPI_IN_PLACE, tiles.data(), static_cast<int>(tiles.size()), MPI_FLOAT, MPI_MAX, comm_);
    bytes_ = tiles.size() * sizeof(float);
    tiles_.take(target, tiles, tile_);
    lastMs_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

} // namespace glyphcast::dist
