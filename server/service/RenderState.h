#pragma once

// RenderService's render-thread state and helpers, shared by RenderService.cpp (the sessions'
// frames) and RenderServiceStills.cpp (the still queue). Not for other users.

#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "server/encode/FrameEncoder.h"
#include "server/service/RenderService.h"
#include "server/service/RendererPool.h"
#include "server/service/SceneCache.h"

#include <memory>
#include <string>

namespace glyphcast::service {

struct RenderService::RenderState {
    std::unique_ptr<gl::EglContext> context;
    std::unique_ptr<SceneCache> scenes;
    RendererPool renderers;
    std::unique_ptr<encode::FrameEncoder> encoder;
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