#pragma once

#include "renderer/dist/Compositor.h"
#include "renderer/dist/Ranks.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/Scene.h"

#include <cstdint>
#include <vector>

namespace glyphcast::dist {

// One rank's share of a distributed frame (docs/DISTRIBUTED.md): the rank renders its part of
// the data with the two-level culling into its G-buffer, with the whole set's projection; IceT
// composites the G-buffers by depth onto rank 0, which shades the composite, so screen-space
// passes (shading, ambient occlusion, the cell outline) see the whole frame. Each rank's
// culling keeps its own history (its part's pixel owners). Collective: every rank renders
// every frame, with the same camera, size and settings. Render thread only.
class RankRenderer {
public:
    RankRenderer(MPI_Comm comm, const WholeSet& whole);

    struct Frame {
        gl::FrameStats local;        // this rank's part
        double readMs = 0;           // its G-buffer to the host
        Compositor::Times composite;
        double shadeMs = 0;          // rank 0: the composite written back and shaded
        double totalMs = 0;
    };
    Frame render(gl::Scene& scene, const protocol::Camera& camera, int width, int height, const gl::FrameSettings& settings);

    // What this rank's parts are drawn with: `settings` with the whole set's bounds, occlusion
    // reach and column range.
    gl::FrameSettings wholeSettings(gl::FrameSettings settings) const;

    // Rank 0, after a frame: the shaded image, and the glyph at (x, y) from the top left as
    // (rank << 32) | (particle index + 1) on that rank, 0 for the background.
    view::Image read(bool withDepth = false) const { return renderer_.read(withDepth); }
    std::uint64_t globalIdAt(int x, int y) const;
    gl::FrameRenderer& renderer() { return renderer_; }

private:
    MPI_Comm comm_;
    int rank_ = 0;
    WholeSet whole_;
    gl::FrameRenderer renderer_;
    Compositor compositor_;
    std::vector<std::uint64_t> globalIds_;  // rank 0: GL row order
    int width_ = 0, height_ = 0;
};

} // namespace glyphcast::dist
