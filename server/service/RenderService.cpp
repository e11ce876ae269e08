#include "server/service/RenderService.h"
#include "server/service/RenderState.h"

#include "protocol/FrameHeader.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/GlError.h"
#include "renderer/gl/Scene.h"
#include "server/encode/FrameEncoder.h"
#include "server/service/FrameMessage.h"
#include "server/service/RendererPool.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace glyphcast::service {
namespace {

using protocol::FrameKind;

constexpr auto kStillStarvation = std::chrono::milliseconds(1000);

} // namespace

struct RenderService::Session : FramePacing {
    FrameSink frames;
    TextSink text;
    SessionSettings settings;
    protocol::Camera camera;
    std::uint64_t seq = 0;
    int width = 0, height = 0;
};

// What one session's frame renders: a snapshot of the session taken when it started.
struct RenderService::FrameJob {
    std::uint64_t session = 0, frameId = 0, seq = 0, version = 0;
    SessionSettings settings;
    protocol::Camera camera;
    FrameKind kind = FrameKind::Interactive;
    int fullWidth = 0, fullHeight = 0;
};

RenderService::RenderService(ServiceConfig config) : config_(std::move(config)) {
    if (config_.datasets.empty()) throw std::runtime_error("no data sets to serve");
    std::promise<void> ready;
    std::future<void> started = ready.get_future();
    thread_ = std::thread([this, &ready] { run(&ready); });
    try {
        started.get();
    } catch (...) {
        thread_.join();
        throw;
    }
}

RenderService::~RenderService() { stop(); }

void RenderService::stop() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
}

void RenderService::log(const std::string& line) const {
    if (config_.log) config_.log(line);
}

std::optional<std::uint64_t> RenderService::openSession(FrameSink frames, TextSink text) {
    std::lock_guard lock(mutex_);
    if (stopping_ || sessions_.size() >= config_.maxSessions) return std::nullopt;
    auto s = std::make_shared<Session>();
    s->frames = std::move(frames);
    s->text = std::move(text);
    s->changedAt = Clock::now();
    const std::uint64_t id = nextSession_++;
    sessions_[id] = std::move(s);
    return id;
}

void RenderService::closeSession(std::uint64_t session) {
    {
        std::lock_guard lock(mutex_);
        if (sessions_.erase(session)) closed_.push_back(session);
    }
    wake_.notify_all();
}

std::optional<protocol::Error> RenderService::apply(std::uint64_t id, const protocol::ClientMessage& message) {
    using protocol::Error;
    using protocol::ErrorCode;
    std::unique_lock lock(mutex_);
    const auto it = sessions_.find(id);
    if (it == sessions_.end()) return Error{ErrorCode::Unavailable, "session closed"};
    Session& s = *it->second;
    auto changed = [&] {
        if (s.version != s.shownVersion) stats_.superseded();  // the frame for the previous state never went out
        ++s.version;
        s.changedAt = Clock::now();
    };
    if (const auto* c = std::get_if<protocol::CameraUpdate>(&message)) {
        s.camera = c->camera;
        s.seq = c->seq;
        s.haveCamera = true;
        changed();
    } else if (const auto* v = std::get_if<protocol::Viewport>(&message)) {
        if (!s.haveViewport || v->width != s.width || v->height != s.height) {
            s.width = v->width;
            s.height = v->height;
            s.haveViewport = true;
            changed();
        }
    } else if (const auto* a = std::get_if<protocol::Ack>(&message)) {
        if (s.inFlight && a->frame == s.inFlightFrame) s.inFlight = false;
    } else if (const auto* st = std::get_if<protocol::Settings>(&message)) {
        auto next = applySettings(s.settings, *st, datasetInfo_);
        if (auto* e = std::get_if<Error>(&next)) return *e;
        s.settings = std::get<SessionSettings>(next);
        changed();
    } else {
        return std::nullopt;  // hello and ping are answered by the network layer
    }
    lock.unlock();
    wake_.notify_all();
    return std::nullopt;
}

protocol::Welcome RenderService::welcome(std::uint64_t session) const {
    std::lock_guard lock(mutex_);
    protocol::Welcome w;
    w.session = session;
    w.datasets = datasetInfo_;
    const auto it = sessions_.find(session);
    w.dataset = datasetInfo_[it != sessions_.end() ? it->second->settings.dataset : 0].name;
    w.codecs = {"jpeg", "png"};
    w.limits = config_.limits;
    w.renderer = renderer_;
    return w;
}

std::vector<protocol::DatasetInfo> RenderService::datasets() const {
    std::lock_guard lock(mutex_);
    return datasetInfo_;
}

std::string RenderService::rendererName() const {
    std::lock_guard lock(mutex_);
    return renderer_;
}

RenderService::Stats RenderService::stats() const {
    std::lock_guard lock(mutex_);
    return stats_.snapshot(Clock::now(), sessions_.size());
}

void RenderService::run(std::promise<void>* ready) {
    RenderState state;
    try {
        startUp(state);
    } catch (...) {
        ready->set_exception(std::current_exception());
        return;
    }
    ready->set_value();
    serve(state);
    answerUnservedStills();
    // GL objects before the context: renderers and histories, then scenes.
    state.renderers.clear();
    state.scenes->clear();
}

// The GL context, the encoder, and every data set's first frame.
void RenderService::startUp(RenderState& state) {
    state.context = std::make_unique<gl::EglContext>(gl::EglOptions{config_.eglDevice, false});
    state.encoder = std::make_unique<encode::FrameEncoder>();
    SceneCacheConfig cache;
    cache.capacity = config_.sceneCache;
    cache.grid = config_.grid;
    cache.positions = config_.positions;
    cache.log = [this](const std::string& line) { log(line); };
    state.scenes = std::make_unique<SceneCache>(config_.datasets, std::move(cache));
    std::lock_guard lock(mutex_);
    datasetInfo_ = state.scenes->infos();
    renderer_ = state.context->renderer();
}

std::optional<std::uint64_t> RenderService::nextSession(Clock::time_point now, Clock::time_point* wakeAt) const {
    return nextDue(sessions_, lastServed_, now, config_.stillDelay, wakeAt);
}

// Until stop(): closed sessions' and finished jobs' histories freed, the next due session's
// frame, else a queued still, else a wait for the next change or deadline.
void RenderService::serve(RenderState& state) {
    for (;;) {
        std::unique_lock lock(mutex_);
        if (stopping_) return;
        if (!closed_.empty() || !releasedRenderers_.empty()) {
            const std::vector<std::uint64_t> closed = std::move(closed_), released = std::move(releasedRenderers_);
            closed_.clear();
            releasedRenderers_.clear();
            lock.unlock();
            for (std::uint64_t id : closed) state.renderers.forgetSession(id);  // GL objects: this thread
            for (std::uint64_t key : released) state.renderers.forgetStills(key);
            const std::uint64_t gpuBytes = state.gpuBytes();
            lock.lock();
            stats_.gpuBytesNow(gpuBytes);  // /api/stats shows the memory given back, not the last frame's
            continue;
        }
        const auto now = Clock::now();
        auto wakeAt = Clock::time_point::max();
        if (const std::optional<std::uint64_t> next = nextSession(now, &wakeAt)) {
            lastServed_ = *next;
            lock.unlock();
            renderOne(state, *next);
            continue;
        }
        // Nothing interactive is due: one still, unless a viewer is moving (stillsHeldUntil).
        if (!stillQueue_.empty()) {
            const auto heldUntil = stillsHeldUntil(lastInteractive_, lastStill_, config_.stillDelay, kStillStarvation);
            if (now >= heldUntil) {
                lastStill_ = now;
                lock.unlock();
                renderQueuedStill(state);
                continue;
            }
            wakeAt = std::min(wakeAt, heldUntil);
        }
        if (wakeAt == Clock::time_point::max()) wake_.wait(lock);
        else wake_.wait_until(lock, wakeAt);
    }
}

void RenderService::renderOne(RenderState& state, std::uint64_t id) {
    std::unique_lock lock(mutex_);
    const auto it = sessions_.find(id);
    if (it == sessions_.end()) return;
    const std::shared_ptr<Session> session = it->second;
    Session& s = *session;
    FrameJob job;
    job.session = id;
    job.settings = s.settings;
    job.camera = s.camera;
    job.seq = s.seq;
    job.version = s.version;
    job.kind = s.version != s.shownVersion ? FrameKind::Interactive : FrameKind::Still;
    job.fullWidth = s.width;
    job.fullHeight = s.height;
    job.frameId = nextFrame_++;
    s.rendering = true;
    lock.unlock();
    try {
        sendFrame(state, s, job);
    } catch (const std::exception& e) {
        finishFrame(s, job, false);
        log("session " + std::to_string(id) + ": frame failed: " + e.what());
        s.text(protocol::toJson(protocol::Error{protocol::ErrorCode::Internal, std::string("rendering failed: ") + e.what()}));
    }
}

// Renders the job's frame (interactive ones at the session's scale), encodes it for its kind,
// and sends it with its stats.
void RenderService::sendFrame(RenderState& state, Session& s, const FrameJob& job) {
    const SessionSettings& settings = job.settings;
    gl::Scene& scene = state.scenes->get(settings.dataset, settings.timestep, settings.colourBy);
    const double scale = job.kind == FrameKind::Interactive ? settings.interactiveScale : 1.0;
    const int width = std::max(1, static_cast<int>(std::lround(job.fullWidth * scale)));
    const int height = std::max(1, static_cast<int>(std::lround(job.fullHeight * scale)));
    const auto t0 = Clock::now();
    gl::FrameRenderer& renderer = state.renderers.rendererFor(width, height);
    const glyphcast::gl::FrameStats stats = renderer.render(scene, job.camera, width, height, detail::frameSettings(settings.culling, settings.cellTest, settings.colourBy),
                                                        state.renderers.sessionHistory(job.session));
    const view::Image image = renderer.read();
    const double renderMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    const EncodedImage encoded = encodeFrame(*state.encoder, image, job.kind, {settings.stillFormat, settings.stillQuality, settings.interactiveQuality});
    protocol::FrameHeader header;
    header.frameId = job.frameId;
    header.cameraSeq = job.seq;
    header.width = static_cast<std::uint32_t>(width);
    header.height = static_cast<std::uint32_t>(height);
    header.kind = job.kind;
    header.renderMs = static_cast<float>(renderMs);
    header.encodeMs = static_cast<float>(encoded.encodeMs);
    std::shared_ptr<std::string> message = frameMessage(header, encoded);

    protocol::StatsMessage wire;
    wire.frame = job.frameId;
    wire.renderMs = renderMs;
    wire.encodeMs = encoded.encodeMs;
    wire.bytes = message->size();
    wire.particles = stats.particles;
    wire.glyphsDrawn = stats.glyphsDrawn();
    wire.cellsVisiblePercent = stats.cellsVisiblePercent();
    wire.culling = settings.culling;
    {
        std::lock_guard lock(mutex_);
        stats_.frameSent(Clock::now(), renderMs, encoded.encodeMs, job.kind == FrameKind::Still, message->size(), state.gpuBytes());
    }
    finishFrame(s, job, true);
    s.frames(std::move(message));
    s.text(protocol::toJson(wire));
}

void RenderService::finishFrame(Session& s, const FrameJob& job, bool sent) {
    std::lock_guard lock(mutex_);
    s.rendering = false;
    // A frame that failed is not retried for the same state (the error went out instead).
    if (job.kind == FrameKind::Interactive) {
        s.shownVersion = job.version;
        lastInteractive_ = Clock::now();
    } else {
        s.stillVersion = job.version;
    }
    if (sent) {
        s.inFlight = true;
        s.inFlightFrame = job.frameId;
    }
}

} // namespace glyphcast::service