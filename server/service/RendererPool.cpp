#include "server/service/RendererPool.h"

#include <algorithm>

namespace glyphcast::service {

gl::FrameRenderer& RendererPool::rendererFor(int width, int height) {
    auto it = std::find_if(renderers_.begin(), renderers_.end(), [&](const SizedRenderer& r) { return r.width == width && r.height == height; });
    if (it == renderers_.end()) {
        if (renderers_.size() < kMaxRenderers) renderers_.push_front({width, height, std::make_unique<gl::FrameRenderer>(engine_, cpuThreads_)});
        else {
            renderers_.splice(renderers_.begin(), renderers_, std::prev(renderers_.end()));
            renderers_.front().width = width;
            renderers_.front().height = height;
        }
    } else if (it != renderers_.begin()) {
        renderers_.splice(renderers_.begin(), renderers_, it);
    }
    return *renderers_.front().renderer;
}

void RendererPool::erase(std::map<std::uint64_t, gl::ViewHistory>& map, std::uint64_t key) {
    const auto it = map.find(key);
    if (it == map.end()) return;
    for (SizedRenderer& r : renderers_) r.renderer->forget(it->second);
    map.erase(it);
}

std::uint64_t RendererPool::gpuBytes() const {
    std::uint64_t bytes = 0;
    for (const SizedRenderer& r : renderers_) bytes += r.renderer->gpuBytes();
    for (const auto& [id, h] : sessions_) bytes += h.gpuBytes();
    for (const auto& [id, h] : stills_) bytes += h.gpuBytes();
    return bytes;
}

void RendererPool::clear() {
    renderers_.clear();
    sessions_.clear();
    stills_.clear();
}

} // namespace glyphcast::service