#pragma once

#include "renderer/gl/DepthTiles.h"
#include "renderer/gl/FrameRenderer.h"

#include <mpi.h>

#include <cstdint>
#include <vector>

namespace glyphcast::dist {

// Ranks that cull for each other (docs/DISTRIBUTED.md). After the pre-pass, each rank reduces its
// depth to tiles of `tile` x `tile` pixels on the GPU, each the farthest depth of its pixels (the
// background counting as infinitely far); one all-reduce takes each tile's nearest over the
// ranks: an occluder of some rank lies at least that near at every pixel of the tile. Where that
// is nearer than a pixel's own depth, the pixel takes it with no glyph (gl::DepthTiles, through
// the depth test): the depth test, the pyramid and the culling tests then skip what other ranks'
// glyphs hide. Only the tiles cross to the host. Made and used on the render thread.
// Exact: a glyph is skipped only behind another rank's pre-pass glyph, which that rank draws and
// the composite keeps.
class OccluderShare : public gl::OccluderExchange {
public:
    explicit OccluderShare(MPI_Comm comm, int tile = 8);

    void exchange(gl::GBuffer& target) override;

    double lastMs() const { return lastMs_; }
    std::size_t bytes() const { return bytes_; }  // of the last all-reduce, a rank

private:
    MPI_Comm comm_;
    int tile_;
    gl::DepthTiles tiles_;
    double lastMs_ = 0;
    std::size_t bytes_ = 0;
};

} // namespace glyphcast::dist
