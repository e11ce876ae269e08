#include "server/service/RenderService.h"
#include "server/service/FrameDraw.h"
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
#include "server/service/StreamBudget.h"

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
    std::deque<protocol::Pick> picks;  // waiting for the render thread
    bool keyFrameWanted = false;       // the client's video decoder lost its place
    LinkEstimator link;                // how fast its frames are acknowledged
    JpegBudget jpegBudget;             // a JPEG stream's quality and scale under a budget
    Clock::time_point lastSent{};      // its last interactive frame's
};

// What one session's frame renders: a snapshot of the session taken when it started.
struct RenderService::FrameJob {
    std::uint64_t session = 0, frameId = 0, seq = 0, version = 0;
    SessionSettings settings;
    protocol::Camera camera;
    FrameKind kind = FrameKind::Interactive;
    bool keyFrame = false;  // video: a key frame was asked for
    int fullWidth = 0, fullHeight = 0;
    int budgetKbps = 0;        // the stream's (StatsMessage::budgetKbps)
    int jpegQuality = 80;      // interactive JPEG, under the budget
    double budgetScale = 1.0;  // of the interactive scale, JPEG under the budget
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
        const auto now = Clock::now();
        s.link.acked(a->frame, now);
        if (s.inFlight && a->frame == s.inFlightFrame) {
            s.inFlight = false;
            s.shownAt = now;
        }
    } else if (const auto* p = std::get_if<protocol::Pick>(&message)) {
        if (s.picks.size() >= kMaxQueuedPicks)
            return Error{ErrorCode::Unavailable, "pick " + std::to_string(p->seq) + " refused: " + std::to_string(kMaxQueuedPicks) + " picks are waiting"};
        s.picks.push_back(*p);
    } else if (std::holds_alternative<protocol::KeyFrameRequest>(message)) {
        s.keyFrameWanted = true;
        changed();  // the viewer's picture is broken until the key frame comes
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
    w.codecs = interactiveCodecs();
    w.codecs.push_back("png");
    w.limits = config_.limits;
    w.renderer = renderer_;
    w.engine = engine_;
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

std::string RenderService::engineName() const {
    std::lock_guard lock(mutex_);
    return engine_;
}

RenderService::Stats RenderService::stats() const {
    std::lock_guard lock(mutex_);
    Stats s = stats_.snapshot(Clock::now(), sessions_.size());
    if (cache_) {
        const TimestepCache::Stats c = cache_->stats();
        s.cacheBudgetBytes = c.budgetBytes;
        s.cacheBytes = c.bytes;
        s.cacheEntries = c.entries;
        s.cacheLoading = c.queued + c.loading;
        s.cacheLoads = c.loads;
        s.cacheFailedLoads = c.failedLoads;
        s.cacheEvictions = c.evictions;
        s.cacheKeptLayouts = c.keptLayouts;
        s.cacheHits = c.hits;
        s.cacheMisses = c.misses;
        s.cacheLoadMsMean = c.loads ? c.totalLoadMs / static_cast<double>(c.loads) : 0.0;
    }
    if (config_.draw) config_.draw->fillStats(s);
    return s;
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
    {
        std::lock_guard lock(mutex_);
        cache_ = nullptr;
    }
    // GL objects before the context: renderers and histories, then scenes.
    state.renderers.clear();
    state.shown.clear();
    state.scenes->clear();
}

TimestepCacheConfig cacheConfigOf(const ServiceConfig& config) {
    TimestepCacheConfig cache;
    cache.budgetBytes = config.cacheBytes;
    cache.loaders = config.loaders;
    cache.poll = config.poll;
    cache.grid = config.grid;
    cache.positions = config.positions;
    cache.residency = gl::FrameRenderer::resolve(config.renderer) == protocol::RendererKind::Cpu ? gl::Residency::Host : gl::Residency::Gpu;
    cache.keepLayouts = config.keepLayouts;
    cache.log = config.log;
    cache.beforeLoad = config.beforeLoad;
    cache.wrapSource = config.wrapSource;
    return cache;
}

gl::EglOptions eglOptionsOf(const ServiceConfig& config) {
    gl::EglOptions egl{config.eglDevice, false};
    egl.hardwareIndex = config.eglHardwareIndex;
    return egl;
}

// The GL context, the encoder, and every data set's first frame.
void RenderService::startUp(RenderState& state) {
    state.context = std::make_unique<gl::EglContext>(eglOptionsOf(config_));
    const protocol::RendererKind engine = gl::FrameRenderer::resolve(config_.renderer);
    state.renderers.setEngine(engine, config_.cpuThreads);
    state.encoder = std::make_unique<encode::FrameEncoder>();
    TimestepCacheConfig cache = cacheConfigOf(config_);
    cache.log = [this](const std::string& line) { log(line); };
    cache.changed = [this] {
        {
            std::lock_guard lock(mutex_);
            dataChanged_ = true;
        }
        wake_.notify_all();
    };
    state.scenes = std::make_unique<TimestepCache>(config_.datasets, std::move(cache));
    std::lock_guard lock(mutex_);
    datasetInfo_ = state.scenes->infos();
    infosVersion_ = state.scenes->infosVersion();
    cache_ = state.scenes.get();
    engine_ = std::string(protocol::rendererKindName(engine));
    if (engine == protocol::RendererKind::Cpu) {
        const unsigned threads = cpu::RayCaster(config_.cpuThreads).threads();
        renderer_ = "cpu ray caster, " + std::to_string(threads) + " thread" + (threads == 1 ? "" : "s");
    } else {
        renderer_ = "gl, " + state.context->renderer();
    }
}

std::optional<std::uint64_t> RenderService::nextSession(Clock::time_point now, Clock::time_point* wakeAt) const {
    return nextDue(sessions_, lastServed_, now, config_.stillDelay, wakeAt);
}

// Until stop(): closed sessions' and finished jobs' histories freed, the next due session's
// frame, else a queued still, else a wait for the next change or deadline.
void RenderService::serve(RenderState& state) {
    std::vector<FrameKey> now, next;
    for (;;) {
        std::unique_lock lock(mutex_);
        if (stopping_) return;
        if (!closed_.empty() || !releasedRenderers_.empty()) {
            const std::vector<std::uint64_t> closed = std::move(closed_), released = std::move(releasedRenderers_);
            closed_.clear();
            releasedRenderers_.clear();
            lock.unlock();
            for (std::uint64_t id : closed) {
                state.renderers.forgetSession(id);  // GL objects: this thread
                if (config_.draw) config_.draw->forget(ViewOf{false, id});
                state.shown.erase(id);
                state.videos.erase(id);
            }
            for (std::uint64_t key : released) {
                state.renderers.forgetStills(key);
                if (config_.draw) config_.draw->forget(ViewOf{true, key});
            }
            const std::uint64_t gpuBytes = state.gpuBytes();
            lock.lock();
            stats_.gpuBytesNow(gpuBytes);  // /api/stats shows the memory given back, not the last frame's
            stats_.videoEncodersNow(state.videos.size(), state.videoBytes());
            continue;
        }
        if (dataChanged_) {
            lock.unlock();
            takeDataChanges(state);
            continue;
        }
        // The cache loads what is shown now, then what playing viewers and jobs show next.
        collectWants(now, next);
        lock.unlock();
        state.scenes->want(now, next);
        lock.lock();
        if (stopping_) return;
        // A pick first: it costs a frame, and the viewer is waiting on it.
        if (const std::optional<std::uint64_t> picking = sessionWithPick()) {
            lock.unlock();
            servePick(state, *picking);
            continue;
        }
        const auto t = Clock::now();
        auto wakeAt = Clock::time_point::max();
        if (const std::optional<std::uint64_t> due = nextSession(t, &wakeAt)) {
            lastServed_ = *due;
            lock.unlock();
            renderOne(state, *due);
            continue;
        }
        // Nothing interactive is due: one still whose timestep is ready, unless a viewer is
        // moving (stillsHeldUntil). The others wait for their loads, which wake this thread.
        const bool stillReady = std::any_of(stillQueue_.begin(), stillQueue_.end(), [&](const QueuedStill& q) {
            return state.scenes->settled({q.request.dataset, q.request.timestep, q.request.colourBy});
        });
        if (stillReady) {
            const auto heldUntil = stillsHeldUntil(lastInteractive_, lastStill_, config_.stillDelay, kStillStarvation);
            if (t >= heldUntil) {
                lastStill_ = t;
                lock.unlock();
                renderQueuedStill(state);
                continue;
            }
            wakeAt = std::min(wakeAt, heldUntil);
        }
        if (!dataChanged_ && closed_.empty() && releasedRenderers_.empty()) {
            if (wakeAt == Clock::time_point::max()) wake_.wait(lock);
            else wake_.wait_until(lock, wakeAt);
        }
    }
}

void RenderService::collectWants(std::vector<FrameKey>& now, std::vector<FrameKey>& next) const {
    now.clear();
    next.clear();
    std::vector<std::pair<FrameKey, int>> playing;  // (shown now, direction) of sessions that play
    std::vector<bool> loops;
    for (const auto& [id, session] : sessions_) {
        const Session& s = *session;
        const FrameKey key{s.settings.dataset, s.settings.timestep, s.settings.colourBy};
        now.push_back(key);
        if (s.settings.playing) {
            playing.emplace_back(key, s.settings.playDirection);
            loops.push_back(s.settings.loop);
        }
    }
    for (const QueuedStill& q : stillQueue_) now.push_back({q.request.dataset, q.request.timestep, q.request.colourBy});
    // Nearest first: every player's next timestep, then the one after, ...
    for (std::size_t k = 1; k <= kPrefetchAhead; ++k) {
        for (std::size_t i = 0; i < playing.size(); ++i) {
            const auto& [key, direction] = playing[i];
            const std::int64_t count = static_cast<std::int64_t>(datasetInfo_[key.dataset].timesteps);
            std::int64_t t = static_cast<std::int64_t>(key.timestep) + direction * static_cast<std::int64_t>(k);
            if (t < 0 || t >= count) {
                if (!loops[i] || count <= 1) continue;
                t = ((t % count) + count) % count;
            }
            next.push_back({key.dataset, static_cast<std::uint64_t>(t), key.colourBy});
        }
        for (const QueuedStill& q : stillQueue_)
            if (k <= q.request.upcoming.size()) next.push_back({q.request.dataset, q.request.upcoming[k - 1], q.request.colourBy});
    }
}

void RenderService::takeDataChanges(RenderState& state) {
    const std::uint64_t version = state.scenes->infosVersion();
    std::vector<protocol::DatasetInfo> infos;
    std::vector<TextSink> sinks;
    {
        std::lock_guard lock(mutex_);
        dataChanged_ = false;
        for (auto& [id, s] : sessions_)
            if (s->awaitingLoad) s->loadLanded = true;
        if (version != infosVersion_) {
            infosVersion_ = version;
            datasetInfo_ = state.scenes->infos();
            infos = datasetInfo_;
            for (auto& [id, s] : sessions_) sinks.push_back(s->text);
        }
    }
    if (sinks.empty()) return;
    const std::string update = protocol::datasetsUpdateJson(infos);
    for (const TextSink& text : sinks) text(update);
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
    // A timestep that landed while the session waited is news: an interactive frame, the still later.
    job.kind = s.version != s.shownVersion || s.awaitingLoad ? FrameKind::Interactive : FrameKind::Still;
    job.fullWidth = s.width;
    job.fullHeight = s.height;
    job.frameId = nextFrame_++;
    if (job.kind == FrameKind::Interactive) {
        job.keyFrame = s.keyFrameWanted;
        s.keyFrameWanted = false;
    }
    job.budgetKbps = s.link.budgetKbps(s.settings.maxKbps);
    job.jpegQuality = s.jpegBudget.qualityFor(s.settings.interactiveQuality);
    job.budgetScale = s.settings.interactiveCodec == protocol::Codec::Jpeg ? s.jpegBudget.scale : 1.0;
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
// and sends it with its stats. A timestep still loading: the scene shown last, when the job
// has something new for it (a camera, a size, settings), else nothing until the load lands.
void RenderService::sendFrame(RenderState& state, Session& s, const FrameJob& job) {
    const SessionSettings& settings = job.settings;
    const FrameKey key{settings.dataset, settings.timestep, settings.colourBy};
    RenderState::Shown& shown = state.shown[job.session];
    TimestepCache::Lookup wanted = state.scenes->acquire(key);
    std::shared_ptr<gl::Scene> scene = wanted.scene;
    FrameKey shows = key;
    if (wanted.state != TimestepCache::State::Ready) {
        const bool failed = wanted.state == TimestepCache::State::Failed;
        if (shown.reported != key || shown.reportedFailed != failed) {
            shown.reported = key;
            shown.reportedFailed = failed;
            protocol::TimestepState t;
            t.dataset = datasetName(settings.dataset);
            t.timestep = settings.timestep;
            t.failed = failed;
            t.message = wanted.error;
            s.text(protocol::toJson(t));
        }
        // Whether the picture would change with the scene it has: playback settings do not.
        auto picture = [](SessionSettings v) {
            v.timestep = 0;
            v.playing = false;
            v.playDirection = 1;
            v.loop = true;
            return v;
        };
        const SessionSettings asked = picture(settings), before = picture(shown.settings);
        const bool news = shown.scene && job.kind == FrameKind::Interactive &&
                          (job.seq != shown.seq || job.fullWidth != shown.width || job.fullHeight != shown.height || asked != before);
        const bool loading = wanted.state == TimestepCache::State::Loading;
        if (!news) {
            skipFrame(s, job, loading);
            return;
        }
        scene = shown.scene;
        shows = shown.key;
        markAwaiting(s, loading);
    } else {
        shown.reported.reset();
        shown.scene = scene;
        shown.column = wanted.column;
        shown.key = key;
        markAwaiting(s, false);
    }
    shown.seq = job.seq;
    shown.width = job.fullWidth;
    shown.height = job.fullHeight;
    shown.settings = settings;

    const double scale = job.kind == FrameKind::Interactive ? settings.interactiveScale * job.budgetScale : 1.0;
    const int width = std::max(1, static_cast<int>(std::lround(job.fullWidth * scale)));
    const int height = std::max(1, static_cast<int>(std::lround(job.fullHeight * scale)));
    const auto t0 = Clock::now();
    gl::FrameRenderer& renderer = state.renderers.rendererFor(width, height);
    gl::FrameSettings frameSettings = detail::frameSettings(settings.culling, settings.cellTest, shown.column.get(), settings.colourMap, settings.colourRange);
    frameSettings.highlight = detail::highlightGlyphs(shown, *scene, settings.highlight);
    frameSettings.hiddenTypes = detail::typeBits(*scene, settings.hiddenTypes);
    frameSettings.clip = settings.clip;
    frameSettings.look = settings.look;
    frameSettings.cellOutline = settings.outline;
    frameSettings.ambientOcclusion = settings.ambientOcclusion == protocol::AoMode::Always ||
                                     (settings.ambientOcclusion == protocol::AoMode::Stills && job.kind == FrameKind::Still);
    const FrameOrder order{shows, ViewOf{false, job.session}, job.camera, width, height, frameSettings, settings.highlight};
    const glyphcast::gl::FrameStats stats = detail::drawFrame(config_.draw.get(), renderer, *scene, order, state.renderers.sessionHistory(job.session));
    const view::Image image = renderer.read();
    const double renderMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    const EncodedImage encoded = job.kind == FrameKind::Interactive && settings.interactiveCodec == protocol::Codec::H264
                                     ? encodeVideo(state, job, image, job.budgetKbps)
                                     : encodeFrame(*state.encoder, image, job.kind, {settings.stillFormat, settings.stillQuality, job.jpegQuality});
    if (job.kind == FrameKind::Interactive && settings.interactiveCodec != protocol::Codec::H264) state.videos.erase(job.session);
    protocol::FrameHeader header;
    header.frameId = job.frameId;
    header.cameraSeq = job.seq;
    header.width = static_cast<std::uint32_t>(width);
    header.height = static_cast<std::uint32_t>(height);
    header.kind = job.kind;
    header.reducedScale = width != job.fullWidth || height != job.fullHeight;
    header.splats = renderer.splatsShown();
    header.quantized = scene->positionStorage() == data::PositionStorage::Quantized16;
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
    wire.spheresTested = stats.spheresTested;
    wire.clipped = stats.culledByClip;
    wire.budgetKbps = job.budgetKbps;
    wire.culling = settings.culling;
    wire.dataset = datasetName(shows.dataset);
    wire.timestep = shows.timestep;
    if (const gl::ScalarColumn* column = frameSettings.column) {
        const glm::vec2 range = gl::FrameRenderer::colourRangeOf(*column, frameSettings);
        wire.column = column->name();
        wire.colourMap = frameSettings.colourMap;
        wire.colourLo = range.x;
        wire.colourHi = range.y;
    }
    {
        std::lock_guard lock(mutex_);
        stats_.frameSent(Clock::now(), renderMs, encoded.encodeMs, job.kind == FrameKind::Still, message->size(), state.gpuBytes());
        stats_.videoEncodersNow(state.videos.size(), state.videoBytes());
        if (encoded.keyFrame) stats_.keyFrameSent();
        const auto now = Clock::now();
        s.link.sent(job.frameId, message->size(), now);
        wire.linkKbps = s.link.kbps().value_or(0.0);
        if (job.kind == FrameKind::Interactive) {
            const double intervalMs = s.lastSent == Clock::time_point{} ? 33.0 : std::chrono::duration<double, std::milli>(now - s.lastSent).count();
            if (encoded.codec == protocol::Codec::Jpeg) s.jpegBudget.update(message->size(), intervalMs, job.budgetKbps, settings.interactiveQuality);
            s.lastSent = now;
        }
    }
    finishFrame(s, job, true);
    s.frames(std::move(message));
    s.text(protocol::toJson(wire));
}

// The session's next video picture: its encoder made anew for a new size (the stream starts
// again with a key frame), its budget updated in place. An encoder that failed is dropped, so
// the next frame starts a new stream rather than continue a broken one.
EncodedImage RenderService::encodeVideo(RenderState& state, const FrameJob& job, const view::Image& image, int maxKbps) {
    std::unique_ptr<encode::VideoEncoder>& encoder = state.videos[job.session];
    try {
        if (!encoder || encoder->width() != image.width || encoder->height() != image.height)
            encoder = std::make_unique<encode::VideoEncoder>(image.width, image.height, encode::VideoOptions{.maxKbps = maxKbps});
        encoder->setMaxKbps(maxKbps);
        encode::VideoPacket packet = encoder->encode(image, Clock::now(), job.keyFrame);
        EncodedImage out;
        out.bytes = std::move(packet.bytes);
        out.codec = protocol::Codec::H264;
        out.keyFrame = packet.key;
        out.encodeMs = packet.encodeMs;
        return out;
    } catch (...) {
        state.videos.erase(job.session);
        throw;
    }
}

std::optional<std::uint64_t> RenderService::sessionWithPick() const {
    for (const auto& [id, s] : sessions_)
        if (!s->picks.empty() && !s->rendering) return id;
    return std::nullopt;
}

// The pick's pixel of the session's view at its full size, rendered as its still would be
// (the scene it was shown last, its camera now: the culling is exact, so the id buffer is
// the reference's), then the particle under it looked up in the scene.
void RenderService::servePick(RenderState& state, std::uint64_t id) {
    std::unique_lock lock(mutex_);
    const auto it = sessions_.find(id);
    if (it == sessions_.end() || it->second->picks.empty()) return;
    const std::shared_ptr<Session> session = it->second;
    Session& s = *session;
    const protocol::Pick pick = s.picks.front();
    s.picks.pop_front();
    const protocol::Camera camera = s.camera;
    const int width = s.width, height = s.height;
    const bool ready = s.haveCamera && s.haveViewport;
    lock.unlock();
    ShownFrame& shown = state.shown[id];
    protocol::PickResult result;
    result.seq = pick.seq;
    if (!ready || !shown.scene) {
        s.text(protocol::toJson(protocol::Error{protocol::ErrorCode::Unavailable, "pick " + std::to_string(pick.seq) + ": nothing shown yet"}));
        return;
    }
    const gl::Scene& scene = *shown.scene;
    result.dataset = datasetName(shown.key.dataset);
    result.timestep = shown.key.timestep;
    try {
        gl::FrameRenderer& renderer = state.renderers.rendererFor(width, height);
        gl::FrameSettings fs = detail::frameSettings(shown.settings.culling, shown.settings.cellTest, shown.column.get());
        fs.hiddenTypes = detail::typeBits(*shown.scene, shown.settings.hiddenTypes);  // what the viewer sees is what is picked
        fs.clip = shown.settings.clip;
        fs.look = shown.settings.look;
        detail::drawFrame(config_.draw.get(), renderer, *shown.scene, FrameOrder{shown.key, ViewOf{false, id}, camera, width, height, fs, {}},
                          state.renderers.sessionHistory(id));
        const int px = std::min(width - 1, static_cast<int>(pick.x * width)), py = std::min(height - 1, static_cast<int>(pick.y * height));
        std::uint32_t glyph = renderer.idAt(px, py);
        if (config_.draw) {
            // On ranks: the glyph of whichever rank drew the pixel; another's describes its particle.
            const std::uint64_t global = config_.draw->globalIdAt(px, py);
            glyph = static_cast<std::uint32_t>(global);
            if (const int rank = static_cast<int>(global >> 32); glyph > 0 && rank != 0) {
                if (auto described = config_.draw->describe(rank, shown.key, glyph - 1)) {
                    described->seq = result.seq;
                    described->dataset = result.dataset;
                    described->timestep = result.timestep;
                    result = std::move(*described);
                }
                glyph = 0;  // not a particle of this rank's scene
            }
        }
        if (glyph > 0 && glyph <= scene.particles().size()) {
            const std::size_t index = glyph - 1;
            const data::ParticleSet& set = scene.particles();
            const auto& keys = scene.keys();
            result.hit = true;
            result.id = keys ? keys->keyOf[index] : static_cast<std::uint32_t>(index);
            result.idIsFileId = keys && keys->ids;
            result.typeName = set.types[set.typeOf(index)].name;
            const glm::dvec3 p = set.origin + glm::dvec3(set.positionOf(index));
            result.position = {p.x, p.y, p.z};
            result.radius = set.radiusOf(index);
            for (const std::shared_ptr<gl::ScalarColumn>& c : state.scenes->columnsOf(shown.key.dataset, shown.key.timestep, scene))
                result.values.emplace_back(c->name(), c->valueAt(index));
            if (shown.pickedScene != scene.id()) {
                shown.pickedScene = scene.id();
                shown.picked.clear();
            }
            if (shown.picked.size() < 64) shown.picked[result.id] = static_cast<std::uint32_t>(index);
        }
    } catch (const std::exception& e) {
        log("session " + std::to_string(id) + ": pick failed: " + e.what());
        s.text(protocol::toJson(protocol::Error{protocol::ErrorCode::Internal, std::string("pick failed: ") + e.what()}));
        return;
    }
    s.text(protocol::toJson(result));
}

std::array<std::uint32_t, 2> detail::highlightGlyphs(ShownFrame& shown, const gl::Scene& scene, const std::vector<std::uint32_t>& ids) {
    if (ids.empty()) return {};
    if (shown.highlightScene == scene.id() && shown.highlightIds == ids) return shown.highlightGlyphs;
    std::array<std::uint32_t, 2> glyphs{};
    const auto& keys = scene.keys();
    for (std::size_t k = 0; k < ids.size() && k < glyphs.size(); ++k) {
        std::uint32_t index = data::SceneKeys::kNoSlot;
        if (shown.pickedScene == scene.id())
            if (const auto p = shown.picked.find(ids[k]); p != shown.picked.end()) index = p->second;
        if (index == data::SceneKeys::kNoSlot) index = keys ? keys->find(ids[k]) : (ids[k] < scene.particles().size() ? ids[k] : data::SceneKeys::kNoSlot);
        glyphs[k] = index == data::SceneKeys::kNoSlot ? 0 : index + 1;
    }
    shown.highlightScene = scene.id();
    shown.highlightIds = ids;
    shown.highlightGlyphs = glyphs;
    return glyphs;
}

std::string RenderService::datasetName(std::size_t dataset) const {
    std::lock_guard lock(mutex_);
    return datasetInfo_.at(dataset).name;
}

// The session waits for its timestep (or, `loading` false, no longer does).
void RenderService::markAwaiting(Session& s, bool loading) {
    std::lock_guard lock(mutex_);
    if (s.awaitingLoad && !loading) s.changedAt = Clock::now();  // the landed timestep's still comes a still delay later
    s.awaitingLoad = loading;
    s.loadLanded = false;
}

// Nothing to send for the job: its timestep is not ready and the last frame showed the rest.
void RenderService::skipFrame(Session& s, const FrameJob& job, bool loading) {
    markAwaiting(s, loading);
    std::lock_guard lock(mutex_);
    s.rendering = false;
    if (job.kind == FrameKind::Interactive) s.shownVersion = job.version;
    else s.stillVersion = job.version;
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