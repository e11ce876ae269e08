#pragma once

// RenderService's render-thread state and helpers, shared by RenderService.cpp (the sessions'
// frames) and RenderServiceStills.cpp (the still queue). Not for other users.

#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "server/encode/FrameEncoder.h"
#include "server/service/RenderService.h"
#include "server/service/RendererPool.h"
#include "server/service/TimestepCache.h"

#include <map>
#include <memory>
#include <string>

namespace glyphcast::service {

struct RenderService::RenderState {
    std::unique_ptr<gl::EglContext> context;
    std::unique_ptr<TimestepCache> scenes;
    RendererPool renderers;
    std::unique_ptr<encode::FrameEncoder> encoder;
    // What each session was shown last (it keeps seeing it while its next timestep loads), and
    // what that frame answered, to tell whether an older scene has anything new to show.
    struct Shown {
        std::shared_ptr<gl::Scene> scene;
        FrameKey key;
        std::uint64_t seq = 0;
        int width = 0, height = 0;
        SessionSettings settings;
        std::optional<FrameKey> reported;  // the key last reported loading or failed, and which
        bool reportedFailed = false;
    };
    std::map<std::uint64_t, Shown> shown;
    std::uint64_t gpuBytes() const { return scenes->gpuBytes() + renderers.gpuBytes(); }
};

namespace detail {

// The renderer's settings of a session's or a still's culling and colouring.
inline gl::FrameSettings frameSettings(protocol::CullingMode culling, protocol::CellTestMethod cellTest, const std::string& colourBy) {
    gl::FrameSettings fs;
    fs.culling = culling;
    fs.cellTest = cellTest;
    fs.colourByScalar = !colourBy.empty();
    return fs;
}

} // namespace detail

} // namespace glyphcast::service