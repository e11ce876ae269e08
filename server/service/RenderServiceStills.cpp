// RenderService's still queue: HTTP stills and job frames, rendered when no session is due
// (RenderService::serve decides when), one at a time, on the render thread.

#include "renderer/gl/GlError.h"
#include "renderer/gl/Scene.h"
#include "server/service/RenderService.h"
#include "server/service/RenderState.h"

#include <algorithm>
#include <stdexcept>

namespace glyphcast::service {

using detail::frameSettings;

std::optional<protocol::Error> RenderService::renderStill(StillRequest request, std::function<void(StillResult)> done) {
    using protocol::ErrorCode;
    auto bad = [](std::string message) { return protocol::Error{ErrorCode::BadRequest, std::move(message)}; };
    if (auto invalid = protocol::validateCamera(request.camera)) return bad(*invalid);
    if (request.width < 1 || request.height < 1 || request.width > config_.limits.maxWidth || request.height > config_.limits.maxHeight)
        return bad("the size must be 1.." + std::to_string(config_.limits.maxWidth) + " x 1.." + std::to_string(config_.limits.maxHeight) + " pixels");
    if (request.quality < 1 || request.quality > 100) return bad("quality must be 1..100");
    {
        std::lock_guard lock(mutex_);
        if (request.dataset >= datasetInfo_.size()) return bad("no such data set");
        const protocol::DatasetInfo& info = datasetInfo_[request.dataset];
        if (auto e = protocol::timestepError(info, request.timestep)) return bad(*e);
        if (auto e = protocol::colourByError(info, request.colourBy)) return bad(*e);
        if (stopping_) return protocol::Error{ErrorCode::QueueFull, "the server is shutting down"};
        if (stillQueue_.size() >= kMaxQueuedStills)
            return protocol::Error{ErrorCode::QueueFull, "the render queue is full (" + std::to_string(kMaxQueuedStills) + " stills)"};
        stillQueue_.push_back({std::move(request), std::move(done), Clock::now()});
    }
    wake_.notify_all();
    return std::nullopt;
}

void RenderService::releaseRenderer(std::uint64_t rendererKey) {
    {
        std::lock_guard lock(mutex_);
        releasedRenderers_.push_back(rendererKey);
    }
    wake_.notify_all();
}

std::size_t RenderService::queuedStills() const {
    std::lock_guard lock(mutex_);
    return stillQueue_.size();
}

// The first queued still whose timestep is ready (or failed to load); the others wait for theirs.
void RenderService::renderQueuedStill(RenderState& state) {
    std::unique_lock lock(mutex_);
    const auto ready = std::find_if(stillQueue_.begin(), stillQueue_.end(), [&](const QueuedStill& q) {
        return state.scenes->settled({q.request.dataset, q.request.timestep, q.request.colourBy});
    });
    if (ready == stillQueue_.end()) return;
    QueuedStill job = std::move(*ready);
    stillQueue_.erase(ready);
    lock.unlock();
    const auto waited = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - job.queued);
    if (job.request.rendererKey == 0 && waited > config_.stillQueueWait) {
        StillResult refused;
        refused.format = job.request.format;
        refused.refusal = protocol::Error{protocol::ErrorCode::QueueFull, "the still waited " + std::to_string(waited.count()) +
                                                                              " ms for the renderer; the server is busy, try again"};
        return job.done(std::move(refused));
    }
    job.done(renderStillNow(state, job.request));
}

StillResult RenderService::renderStillNow(RenderState& state, const StillRequest& r) {
    StillResult result;
    result.format = r.format;
    result.width = r.width;
    result.height = r.height;
    try {
        const TimestepCache::Lookup found = state.scenes->acquire({r.dataset, r.timestep, r.colourBy});
        if (found.state != TimestepCache::State::Ready)
            throw std::runtime_error(found.state == TimestepCache::State::Failed ? found.error : "timestep " + std::to_string(r.timestep) + " is not loaded");
        gl::Scene& scene = *found.scene;
        gl::FrameRenderer& renderer = state.renderers.rendererFor(r.width, r.height);
        const auto t0 = Clock::now();
        gl::FrameSettings fs = frameSettings(r.culling, r.cellTest, found.column.get(), r.colourMap, r.colourRange);
        fs.hiddenTypes = detail::typeBits(scene, r.hiddenTypes);
        fs.clip = r.clip;
        fs.look = r.look;
        fs.cellOutline = r.outline;
        fs.ambientOcclusion = r.ambientOcclusion;
        detail::drawFrame(config_.draw.get(), renderer, scene, FrameOrder{{r.dataset, r.timestep, r.colourBy}, ViewOf{true, r.rendererKey}, r.camera, r.width, r.height, fs, {}},
                          state.renderers.stillHistory(r.rendererKey));
        const view::Image image = renderer.read(r.format == protocol::ImageFormat::Exr);
        result.renderMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        const auto t1 = Clock::now();
        if (r.format == protocol::ImageFormat::Jpeg) result.bytes = state.encoder->jpeg(image, r.quality, true);
        else if (r.format == protocol::ImageFormat::Png) result.bytes = state.encoder->png(image, 1);
        else result.bytes = encode::encodeImage(image, r.format);
        result.encodeMs = std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
    } catch (const std::exception& e) {
        result.bytes.clear();
        result.error = std::string("rendering failed: ") + e.what();
        log("still: " + result.error);
    }
    return result;
}

// Stills still queued at the end are answered, not dropped silently.
void RenderService::answerUnservedStills() {
    std::deque<QueuedStill> unserved;
    {
        std::lock_guard lock(mutex_);
        unserved.swap(stillQueue_);
    }
    for (QueuedStill& q : unserved) {
        StillResult r;
        r.format = q.request.format;
        r.error = "the server is shutting down";
        q.done(std::move(r));
    }
}

} // namespace glyphcast::service