#pragma once

// How the render thread draws a frame: on one process the renderer itself; on MPI ranks
// (server/ranks, docs/DISTRIBUTED.md) every rank's part of the data, composited onto rank 0.
// RenderService calls it, when ServiceConfig::draw is set, wherever it would render.

#include "protocol/Camera.h"
#include "protocol/Messages.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/Scene.h"
#include "server/service/ServiceStats.h"
#include "server/service/TimestepCache.h"

#include <cstdint>
#include <optional>
#include <vector>

namespace glyphcast::service {

// Whose view history a frame carries (RendererPool): a session's, or a still renderer key's.
struct ViewOf {
    bool still = false;
    std::uint64_t id = 0;
};

// A frame as another process holding the same data set draws it: the scene by its key, the
// column by the key's name, the rest as given (settings.column is resolved there).
struct FrameOrder {
    FrameKey key;
    ViewOf view;
    protocol::Camera camera;
    int width = 0, height = 0;
    gl::FrameSettings settings;
    // The particles drawn highlighted, by their keys (settings.highlight names glyphs of this
    // process's part only): every rank finds its own.
    std::vector<std::uint32_t> highlightKeys;
};

class FrameDraw {
public:
    virtual ~FrameDraw() = default;
    // Draws `order` over `scene` (this process's part of it) into `renderer` with `history`:
    // afterwards its G-buffer and shaded colour hold the whole frame. Render thread only.
    virtual gl::FrameStats draw(gl::FrameRenderer& renderer, gl::Scene& scene, const FrameOrder& order, gl::ViewHistory& history) = 0;
    // The last frame's glyph at (x, y) from the top left: (rank << 32) | (index + 1 in that
    // rank's part), 0 for the background.
    virtual std::uint64_t globalIdAt(int x, int y) const = 0;
    // What a pick reports of particle `index` of rank `rank`'s part of `key`'s timestep (its
    // id, type, position, radius and column values), or nullopt when that rank no longer holds it.
    virtual std::optional<protocol::PickResult> describe(int rank, const FrameKey& key, std::uint32_t index) = 0;
    // A session closed or a job finished: every rank frees that view's history.
    virtual void forget(const ViewOf& view) = 0;
    // The ranks' part of /api/stats.
    virtual void fillStats(StatsSnapshot& stats) const = 0;
};

} // namespace glyphcast::service
