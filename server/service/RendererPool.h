#pragma once

// The renderers a server draws with. Frame buffers are shared: one FrameRenderer per frame
// size (most recently used first, at most kMaxRenderers), and per viewer only what its frames
// carry from one to the next (a ViewHistory): each session's, and each job's (by renderer key).
// Render thread only (GL objects).

#include "renderer/gl/FrameRenderer.h"

#include <cstdint>
#include <list>
#include <map>
#include <memory>

namespace glyphcast::service {

class RendererPool {
public:
    static constexpr std::size_t kMaxRenderers = 4;

    // The renderer for frames of this size; the least recently used one takes a new size when
    // there are kMaxRenderers already (its buffers are reallocated).
    gl::FrameRenderer& rendererFor(int width, int height);
    // What the renderers it makes draw with (gl::FrameRenderer's engine and CPU threads).
    void setEngine(protocol::RendererKind engine, unsigned cpuThreads) {
        engine_ = engine;
        cpuThreads_ = cpuThreads;
    }
    protocol::RendererKind engine() const { return engine_; }
    gl::ViewHistory& sessionHistory(std::uint64_t session) { return sessions_[session]; }
    gl::ViewHistory& stillHistory(std::uint64_t rendererKey) { return stills_[rendererKey]; }
    void forgetSession(std::uint64_t session) { erase(sessions_, session); }
    void forgetStills(std::uint64_t rendererKey) { erase(stills_, rendererKey); }

    std::uint64_t gpuBytes() const;  // the renderers' frame buffers and every view's history
    void clear();

private:
    struct SizedRenderer {
        int width, height;
        std::unique_ptr<gl::FrameRenderer> renderer;
    };
    void erase(std::map<std::uint64_t, gl::ViewHistory>& map, std::uint64_t key);

    protocol::RendererKind engine_ = protocol::RendererKind::Gl;
    unsigned cpuThreads_ = 0;
    std::list<SizedRenderer> renderers_;
    std::map<std::uint64_t, gl::ViewHistory> sessions_;  // by session
    std::map<std::uint64_t, gl::ViewHistory> stills_;    // by StillRequest::rendererKey
};

} // namespace glyphcast::service