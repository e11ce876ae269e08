#pragma once

#include "renderer/dist/Compositor.h"
#include "renderer/dist/OccluderShare.h"
#include "renderer/dist/Ranks.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/Scene.h"

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace glyphcast::dist {

// One rank's share of a distributed frame (docs/DISTRIBUTED.md): the rank renders its part of
// the data with the two-level culling into its G-buffer, with the whole set's projection; IceT
// composites the G-buffers by depth onto rank 0, which shades the composite, so screen-space
// passes (shading, ambient occlusion, the cell outline) see the whole frame. Each rank's
// culling keeps its own history (its part's pixel owners). A part's scene carries the whole
// set's facts (data::WholeSetFacts), so every part is drawn with one projection. Collective:
// every rank renders every frame, with the same camera, size and settings. Render thread only.
class RankRenderer {
public:
    // `shareOccluders`: the ranks cull for each other (OccluderShare); else plain sort-last.
    RankRenderer(MPI_Comm comm, bool shareOccluders);

    struct Frame {
        gl::FrameStats local;        // this rank's part
        double shareMs = 0;          // the occluders' exchange (OccluderShare)
        double readMs = 0;           // its G-buffer to the host
        Compositor::Times composite;
        double shadeMs = 0;          // rank 0: the composite written back and shaded
        double totalMs = 0;
    };
    // Into `renderer` (whose G-buffer and colour then hold the whole frame on rank 0), with
    // `history` (a viewer's, as FrameRenderer::render takes it) or the renderer's own.
    // `highlightKeys` (the same on every rank, at most 2): the particles drawn highlighted, by
    // their keys (settings.highlight is ignored: it names glyphs of one part); each rank finds
    // those it holds.
    Frame render(gl::FrameRenderer& renderer, gl::Scene& scene, const protocol::Camera& camera, int width, int height, const gl::FrameSettings& settings,
                 gl::ViewHistory* history = nullptr, const std::vector<std::uint32_t>& highlightKeys = {});
    // Takes part in a frame without a scene (this rank has no part of it, or its load failed):
    // an empty G-buffer composited with the others'.
    Frame renderNothing(int width, int height, bool normals, const std::vector<std::uint32_t>& highlightKeys = {});

    // Rank 0, after a frame: the glyph at (x, y) from the top left as (rank << 32) | (particle
    // index + 1) on that rank, 0 for the background.
    std::uint64_t globalIdAt(int x, int y) const;

private:
    // Every rank's glyph of each highlighted key, (rank << 32) | (index + 1) (0: no rank holds
    // it), on rank 0; a collective where there are keys.
    std::array<std::uint64_t, 2> gatherHighlights(const gl::Scene* scene, const std::vector<std::uint32_t>& keys) const;
    // Rank 0: the composite's ids of the highlighted glyphs made marks the shading knows, in
    // `settings.highlight`.
    void markHighlights(gl::GBufferLayers& layers, const std::array<std::uint64_t, 2>& glyphs, gl::FrameSettings& settings) const;

    MPI_Comm comm_;
    int rank_ = 0;
    Compositor compositor_;
    std::unique_ptr<OccluderShare> share_;
    std::vector<std::uint64_t> globalIds_;  // rank 0: GL row order
    int width_ = 0, height_ = 0;
};

} // namespace glyphcast::dist
