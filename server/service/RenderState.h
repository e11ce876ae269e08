#pragma once

// RenderService's render-thread state and helpers, shared by RenderService.cpp (the sessions'
// frames) and RenderServiceStills.cpp (the still queue). Not for other users.

#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "server/encode/FrameEncoder.h"
#include "server/encode/VideoEncoder.h"
#include "server/service/FrameDraw.h"
#include "server/service/RenderService.h"
#include "server/service/RendererPool.h"
#include "server/service/TimestepCache.h"

#include <algorithm>
#include <array>
#include <map>
#include <memory>
#include <string>

namespace glyphcast::service {

// What each session was shown last (it keeps seeing it while its next timestep loads), and
// what that frame answered, to tell whether an older scene has anything new to show.
struct ShownFrame {
    std::shared_ptr<gl::Scene> scene;
    std::shared_ptr<gl::ScalarColumn> column;  // what coloured it (null: type colours)
    FrameKey key;
    std::uint64_t seq = 0;
    int width = 0, height = 0;
    SessionSettings settings;
    std::optional<FrameKey> reported;  // the key last reported loading or failed, and which
    bool reportedFailed = false;
    // The highlighted ids resolved to indices of a scene (glyph ids: index + 1, 0 none), and
    // the particles picked in it, whose ids a highlight finds without a search.
    std::uint64_t highlightScene = 0;
    std::vector<std::uint32_t> highlightIds;
    std::array<std::uint32_t, 2> highlightGlyphs{};
    std::uint64_t pickedScene = 0;
    std::map<std::uint32_t, std::uint32_t> picked;  // id -> index in pickedScene
};

struct RenderService::RenderState {
    std::unique_ptr<gl::EglContext> context;
    std::unique_ptr<TimestepCache> scenes;
    RendererPool renderers;
    std::unique_ptr<encode::FrameEncoder> encoder;
    // What each session was shown last (ShownFrame).
    using Shown = ShownFrame;
    std::map<std::uint64_t, Shown> shown;
    // Each video session's encoder, made for its frames' size (a new size: a new encoder, which
    // starts with a key frame); freed when the session closes or goes back to JPEG.
    std::map<std::uint64_t, std::unique_ptr<encode::VideoEncoder>> videos;
    std::uint64_t videoBytes() const {
        std::uint64_t bytes = 0;
        for (const auto& [id, v] : videos) bytes += v ? v->memoryBytes() : 0;
        return bytes;
    }
    std::uint64_t gpuBytes() const { return scenes->gpuBytes() + renderers.gpuBytes(); }
};

namespace detail {

// The glyph ids (index + 1) of the highlighted particles in `scene`, looked up once per scene
// and highlight: in the particles picked there, else through the scene's keys (an index, or a
// linear search when the keys are too sparse for one: once per timestep shown).
std::array<std::uint32_t, 2> highlightGlyphs(ShownFrame& shown, const gl::Scene& scene, const std::vector<std::uint32_t>& ids);

// Draws `order` over `scene`: through `draw` on MPI ranks (every rank's part composited), else
// with the renderer alone.
inline gl::FrameStats drawFrame(FrameDraw* draw, gl::FrameRenderer& renderer, gl::Scene& scene, const FrameOrder& order, gl::ViewHistory& history) {
    if (draw) return draw->draw(renderer, scene, order, history);
    return renderer.render(scene, order.camera, order.width, order.height, order.settings, history);
}

// The bits of `scene`'s types named in `names` (FrameSettings::hiddenTypes).
inline std::array<std::uint32_t, 8> typeBits(const gl::Scene& scene, const std::vector<std::string>& names) {
    std::array<std::uint32_t, 8> bits{};
    if (names.empty()) return bits;
    const std::vector<data::ParticleType>& types = scene.particles().types;
    for (std::size_t t = 0; t < types.size() && t < 256; ++t)
        if (std::find(names.begin(), names.end(), types[t].name) != names.end()) bits[t >> 5] |= 1u << (t & 31u);
    return bits;
}

// The renderer's settings of a session's or a still's culling and colouring: `column` (null:
// type colours) through `map` over `range` (nullopt: the column's own, the timestep's range).
inline gl::FrameSettings frameSettings(protocol::CullingMode culling, protocol::CellTestMethod cellTest, const gl::ScalarColumn* column,
                                       protocol::ColourMap map = protocol::ColourMap::Viridis, const protocol::ColourRange& range = {}) {
    gl::FrameSettings fs;
    fs.culling = culling;
    fs.cellTest = cellTest;
    fs.column = column;
    fs.colourByScalar = false;  // the cache's scenes hold no column of their own
    fs.colourMap = map;
    if (!range.automatic) fs.colourRange = glm::vec2(static_cast<float>(range.lo), static_cast<float>(range.hi));
    return fs;
}

} // namespace detail

} // namespace glyphcast::service