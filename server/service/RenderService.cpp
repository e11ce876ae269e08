#include "server/service/RenderService.h"

#include "protocol/FrameHeader.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/GlError.h"
#include "renderer/gl/Scene.h"
#include "server/encode/FrameEncoder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <list>
#include <stdexcept>
#include <unistd.h>

namespace glyphcast::server {
namespace {

using protocol::FrameKind;

double percentile(std::vector<double> v, double p) {
    if (v.empty()) return 0.0;
    const auto k = static_cast<std::size_t>(std::clamp(p, 0.0, 1.0) * static_cast<double>(v.size() - 1) + 0.5);
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
}

std::uint64_t residentBytes() {
    std::ifstream statm("/proc/self/statm");
    std::uint64_t size = 0, resident = 0;
    statm >> size >> resident;
    return resident * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
}

constexpr std::size_t kTimesKept = 2000;
constexpr auto kStillStarvation = std::chrono::milliseconds(1000);

} // namespace

struct RenderService::Session {
    FrameSink frames;
    TextSink text;
    SessionSettings settings;
    Camera camera;
    std::uint64_t seq = 0;
    bool haveCamera = false;
    int width = 0, height = 0;
    bool haveViewport = false;
    // Every change bumps `version`; a frame answers the version it started from.
    std::uint64_t version = 0, shownVersion = 0, stillVersion = 0;
    Clock::time_point changedAt;
    bool inFlight = false, rendering = false;
    std::uint64_t inFlightFrame = 0;
};

struct RenderService::RenderState {
    struct Key {
        std::size_t dataset;
        std::uint64_t timestep;
        std::string colourBy;
        bool operator==(const Key&) const = default;
    };
    struct CachedScene {
        Key key;
        std::unique_ptr<Scene> scene;
    };
    std::unique_ptr<EglContext> context;
    std::vector<std::unique_ptr<ParticleSource>> sources;
    std::list<CachedScene> scenes;  // most recently used first
    // Frame buffers are shared: one renderer per frame size (most recently used first, at most
    // kMaxRenderers), and per viewer only what its frames carry over (ViewHistory).
    static constexpr std::size_t kMaxRenderers = 4;
    struct SizedRenderer {
        int width, height;
        std::unique_ptr<FrameRenderer> renderer;
    };
    std::list<SizedRenderer> renderers;
    std::map<std::uint64_t, ViewHistory> histories;       // by session
    std::map<std::uint64_t, ViewHistory> stillHistories;  // by StillRequest::rendererKey

    FrameRenderer& rendererFor(int width, int height) {
        auto it = std::find_if(renderers.begin(), renderers.end(), [&](const SizedRenderer& r) { return r.width == width && r.height == height; });
        if (it == renderers.end()) {
            if (renderers.size() < kMaxRenderers) renderers.push_front({width, height, std::make_unique<FrameRenderer>()});
            else {  // the least recently used one takes the new size (its buffers are reallocated)
                renderers.splice(renderers.begin(), renderers, std::prev(renderers.end()));
                renderers.front().width = width;
                renderers.front().height = height;
            }
        } else if (it != renderers.begin()) {
            renderers.splice(renderers.begin(), renderers, it);
        }
        return *renderers.front().renderer;
    }
    void eraseHistory(std::map<std::uint64_t, ViewHistory>& map, std::uint64_t key) {
        const auto it = map.find(key);
        if (it == map.end()) return;
        for (SizedRenderer& r : renderers) r.renderer->forget(it->second);
        map.erase(it);
    }
    std::uint64_t gpuBytes() const {
        std::uint64_t bytes = 0;
        for (const CachedScene& c : scenes) bytes += c.scene->gpuBytes();
        for (const SizedRenderer& r : renderers) bytes += r.renderer->gpuBytes();
        for (const auto& [id, h] : histories) bytes += h.gpuBytes();
        for (const auto& [id, h] : stillHistories) bytes += h.gpuBytes();
        return bytes;
    }
    std::unique_ptr<FrameEncoder> encoder;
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
        if (s.version != s.shownVersion) ++dropped_;  // the frame for the previous state never went out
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
        SessionSettings next = s.settings;
        if (st->dataset) {
            const auto d = std::find_if(datasetInfo_.begin(), datasetInfo_.end(), [&](const auto& info) { return info.name == *st->dataset; });
            if (d == datasetInfo_.end()) return Error{ErrorCode::UnknownDataset, "no data set named \"" + *st->dataset + "\""};
            next.dataset = static_cast<std::size_t>(d - datasetInfo_.begin());
            if (next.dataset != s.settings.dataset) {
                next.timestep = 0;
                next.colourBy.clear();
            }
        }
        const protocol::DatasetInfo& info = datasetInfo_[next.dataset];
        if (st->timestep) {
            if (*st->timestep >= info.timesteps)
                return Error{ErrorCode::BadMessage, "timestep " + std::to_string(*st->timestep) + " of \"" + info.name + "\", which has " +
                                                        std::to_string(info.timesteps)};
            next.timestep = *st->timestep;
        }
        if (st->colourBy) {
            if (!st->colourBy->empty() && std::find(info.colourBy.begin(), info.colourBy.end(), *st->colourBy) == info.colourBy.end())
                return Error{ErrorCode::BadMessage, "\"" + info.name + "\" has no column \"" + *st->colourBy + "\" to colour by"};
            next.colourBy = *st->colourBy;
        }
        if (st->culling) next.culling = *st->culling;
        if (st->cellTest) next.cellTest = *st->cellTest;
        if (st->interactiveQuality) next.interactiveQuality = *st->interactiveQuality;
        if (st->interactiveScale) next.interactiveScale = *st->interactiveScale;
        if (st->stillFormat) next.stillFormat = *st->stillFormat;
        if (st->stillQuality) next.stillQuality = *st->stillQuality;
        s.settings = next;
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
    Stats st;
    st.sessions = sessions_.size();
    st.frames = frames_;
    st.stills = stills_;
    st.dropped = dropped_;
    st.bytesSent = bytesSent_;
    st.gpuBytes = gpuBytes_;
    st.hostBytes = residentBytes();
    const auto now = Clock::now();
    std::vector<double> render, encode;
    std::size_t recent = 0;
    for (const auto& [t, ms] : renderTimes_) {
        render.push_back(ms);
        recent += now - t < std::chrono::seconds(5);
    }
    for (const auto& [t, ms] : encodeTimes_) encode.push_back(ms);
    st.fps = static_cast<double>(recent) / 5.0;
    st.renderP50 = percentile(render, 0.5);
    st.renderP95 = percentile(render, 0.95);
    st.renderP99 = percentile(render, 0.99);
    st.encodeP50 = percentile(encode, 0.5);
    st.encodeP95 = percentile(encode, 0.95);
    st.encodeP99 = percentile(encode, 0.99);
    return st;
}

bool RenderService::due(const Session& s, Clock::time_point now, Clock::time_point* wakeAt) const {
    if (!s.haveCamera || !s.haveViewport || s.inFlight || s.rendering) return false;
    if (s.version != s.shownVersion) return true;
    if (s.stillVersion != s.version) {
        const auto at = s.changedAt + config_.stillDelay;
        if (now >= at) return true;
        *wakeAt = std::min(*wakeAt, at);
    }
    return false;
}

void RenderService::run(std::promise<void>* ready) {
    RenderState state;
    try {
        state.context = std::make_unique<EglContext>(EglOptions{config_.eglDevice, false});
        state.encoder = std::make_unique<FrameEncoder>();
        std::vector<protocol::DatasetInfo> infos;
        for (const DatasetSpec& d : config_.datasets) {
            auto opened = openSource(d.spec);
            if (auto* e = std::get_if<DataError>(&opened)) throw std::runtime_error("data set \"" + d.name + "\": " + e->what());
            auto source = std::move(std::get<std::unique_ptr<ParticleSource>>(opened));
            LoadOptions options;
            std::size_t frame = 0;
            applySpecParams(parseDataSpec(d.spec), options, frame);
            int lastPercent = -1;
            options.progress = [&](std::uint64_t done, std::uint64_t total) {
                const int percent = static_cast<int>(100.0 * static_cast<double>(done) / static_cast<double>(std::max<std::uint64_t>(total, 1)));
                if (percent / 10 != lastPercent / 10) log("loading " + d.name + ": " + std::to_string(percent) + "%");
                lastPercent = percent;
            };
            const auto t0 = Clock::now();
            auto loaded = loadFrame(*source, frame, options);
            if (auto* e = std::get_if<DataError>(&loaded)) throw std::runtime_error("data set \"" + d.name + "\": " + e->what());
            ParticleSet set = std::move(std::get<ParticleSet>(loaded));
            if (set.size() == 0) throw std::runtime_error("data set \"" + d.name + "\" holds no particles");
            protocol::DatasetInfo info;
            info.name = d.name;
            info.source = d.spec;
            info.particles = set.size();
            info.timesteps = source->frameCount();
            info.bounds = set.sphereBounds();
            info.colourBy = source->attributeNames();
            const glm::ivec3 grid = config_.grid.resolve(set.centreBounds());
            auto scene = std::make_unique<Scene>(std::move(set), grid, config_.positions);
            char line[256];
            std::snprintf(line, sizeof line, "loaded %s: %llu particles, %.1f MB on the GPU, in %.1f s", d.name.c_str(),
                          static_cast<unsigned long long>(info.particles), static_cast<double>(scene->gpuBytes()) / 1e6,
                          std::chrono::duration<double>(Clock::now() - t0).count());
            log(line);
            state.scenes.push_back({{infos.size(), frame, ""}, std::move(scene)});
            infos.push_back(std::move(info));
            state.sources.push_back(std::move(source));
        }
        std::lock_guard lock(mutex_);
        datasetInfo_ = std::move(infos);
        renderer_ = state.context->renderer();
    } catch (...) {
        ready->set_exception(std::current_exception());
        return;
    }
    ready->set_value();

    for (;;) {
        std::unique_lock lock(mutex_);
        if (stopping_) break;
        if (!closed_.empty() || !releasedRenderers_.empty()) {
            const std::vector<std::uint64_t> closed = std::move(closed_), released = std::move(releasedRenderers_);
            closed_.clear();
            releasedRenderers_.clear();
            lock.unlock();
            for (std::uint64_t id : closed) state.eraseHistory(state.histories, id);  // GL objects: this thread
            for (std::uint64_t key : released) state.eraseHistory(state.stillHistories, key);
            continue;
        }
        const auto now = Clock::now();
        auto wakeAt = Clock::time_point::max();
        std::optional<std::uint64_t> next;
        // Round-robin: the first due session after the one served last, wrapping around.
        for (auto it = sessions_.upper_bound(lastServed_); it != sessions_.end() && !next; ++it)
            if (due(*it->second, now, &wakeAt)) next = it->first;
        for (auto it = sessions_.begin(); it != sessions_.end() && it->first <= lastServed_ && !next; ++it)
            if (due(*it->second, now, &wakeAt)) next = it->first;
        // Nothing interactive is due: one still, unless a viewer is moving. Between a viewer's
        // frame and its next camera the thread is idle for a network round trip; a still started
        // there would delay that next frame by a whole still, halving the viewer's frame rate. So
        // while a viewer has moved within the still delay, stills wait, but never more than
        // kStillStarvation since the last one, so a job keeps going (about 1 frame a second).
        if (!next && !stillQueue_.empty()) {
            const auto heldUntil = std::min(lastInteractive_ + config_.stillDelay, lastStill_ + kStillStarvation);
            if (now >= heldUntil) {
                lastStill_ = now;
                lock.unlock();
                renderQueuedStill(state);
                continue;
            }
            wakeAt = std::min(wakeAt, heldUntil);
        }
        if (!next) {
            if (wakeAt == Clock::time_point::max()) wake_.wait(lock);
            else wake_.wait_until(lock, wakeAt);
            continue;
        }
        lastServed_ = *next;
        lock.unlock();
        renderOne(state, *next);
    }
    // Stills still queued are answered, not dropped silently.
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
    state.renderers.clear();
    state.histories.clear();
    state.stillHistories.clear();
    state.scenes.clear();
}

// The scene of (data set, timestep, colouring): cached, most recent first; loaded when missing.
Scene& RenderService::sceneFor(RenderState& state, std::size_t dataset, std::uint64_t timestep, const std::string& colourBy) {
    const RenderState::Key key{dataset, timestep, colourBy};
    auto cached = std::find_if(state.scenes.begin(), state.scenes.end(), [&](const auto& c) { return c.key == key; });
    if (cached == state.scenes.end()) {
        LoadOptions options;
        std::size_t ignoredFrame = 0;
        applySpecParams(parseDataSpec(config_.datasets[dataset].spec), options, ignoredFrame);
        options.colourBy = colourBy;
        auto loaded = loadFrame(*state.sources[dataset], static_cast<std::size_t>(timestep), options);
        if (auto* e = std::get_if<DataError>(&loaded)) throw std::runtime_error(e->what());
        ParticleSet set = std::move(std::get<ParticleSet>(loaded));
        const glm::ivec3 grid = config_.grid.resolve(set.centreBounds());
        while (state.scenes.size() >= std::max<std::size_t>(config_.sceneCache, 1)) state.scenes.pop_back();
        state.scenes.push_front({key, std::make_unique<Scene>(std::move(set), grid, config_.positions)});
        cached = state.scenes.begin();
    } else if (cached != state.scenes.begin()) {
        state.scenes.splice(state.scenes.begin(), state.scenes, cached);
        cached = state.scenes.begin();
    }
    return *cached->scene;
}

void RenderService::renderStill(StillRequest request, std::function<void(StillResult)> done) {
    if (auto invalid = validateCamera(request.camera)) throw BadStillRequest(*invalid);
    if (request.width < 1 || request.height < 1 || request.width > config_.limits.maxWidth || request.height > config_.limits.maxHeight)
        throw BadStillRequest("the size must be 1.." + std::to_string(config_.limits.maxWidth) + " x 1.." + std::to_string(config_.limits.maxHeight) +
                              " pixels");
    if (!parseCullingMode(request.culling)) throw BadStillRequest("culling must be none, cell, vertex or both");
    if (!parseCellTestMethod(request.cellTest)) throw BadStillRequest("cell test must be hzb or queries");
    if (request.quality < 1 || request.quality > 100) throw BadStillRequest("quality must be 1..100");
    {
        std::lock_guard lock(mutex_);
        if (request.dataset >= datasetInfo_.size()) throw BadStillRequest("no such data set");
        const protocol::DatasetInfo& info = datasetInfo_[request.dataset];
        if (request.timestep >= info.timesteps)
            throw BadStillRequest("timestep " + std::to_string(request.timestep) + " of \"" + info.name + "\", which has " + std::to_string(info.timesteps));
        if (!request.colourBy.empty() && std::find(info.colourBy.begin(), info.colourBy.end(), request.colourBy) == info.colourBy.end())
            throw BadStillRequest("\"" + info.name + "\" has no column \"" + request.colourBy + "\" to colour by");
        if (stopping_) throw StillQueueFull("the server is shutting down");
        if (stillQueue_.size() >= kMaxQueuedStills) throw StillQueueFull("the render queue is full (" + std::to_string(kMaxQueuedStills) + " stills)");
        stillQueue_.push_back({std::move(request), std::move(done)});
    }
    wake_.notify_all();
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

void RenderService::renderQueuedStill(RenderState& state) {
    std::unique_lock lock(mutex_);
    if (stillQueue_.empty()) return;
    QueuedStill job = std::move(stillQueue_.front());
    stillQueue_.pop_front();
    lock.unlock();
    const StillRequest& r = job.request;
    StillResult result;
    result.format = r.format;
    result.width = r.width;
    result.height = r.height;
    try {
        Scene& scene = sceneFor(state, r.dataset, r.timestep, r.colourBy);
        FrameRenderer& renderer = state.rendererFor(r.width, r.height);
        ViewHistory& history = state.stillHistories[r.rendererKey];
        FrameSettings fs;
        fs.culling = parseCullingMode(r.culling).value_or(CullingMode::Both);
        fs.cellTest = parseCellTestMethod(r.cellTest).value_or(CellTestMethod::Hzb);
        fs.colourByScalar = !r.colourBy.empty();
        const auto t0 = Clock::now();
        renderer.render(scene, r.camera, r.width, r.height, fs, history);
        const Image image = renderer.read(r.format == ImageFormat::Exr);
        result.renderMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        const auto t1 = Clock::now();
        if (r.format == ImageFormat::Jpeg) result.bytes = state.encoder->jpeg(image, r.quality, true);
        else if (r.format == ImageFormat::Png) result.bytes = state.encoder->png(image, 1);
        else result.bytes = encodeImage(image, r.format);
        result.encodeMs = std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
    } catch (const std::exception& e) {
        result.bytes.clear();
        result.error = std::string("rendering failed: ") + e.what();
        log("still: " + result.error);
    }
    job.done(std::move(result));
}

void RenderService::renderOne(RenderState& state, std::uint64_t id) {
    std::unique_lock lock(mutex_);
    const auto it = sessions_.find(id);
    if (it == sessions_.end()) return;
    const std::shared_ptr<Session> session = it->second;
    Session& s = *session;
    const SessionSettings settings = s.settings;
    const Camera camera = s.camera;
    const std::uint64_t seq = s.seq, version = s.version;
    const FrameKind kind = s.version != s.shownVersion ? FrameKind::Interactive : FrameKind::Still;
    const int fullWidth = s.width, fullHeight = s.height;
    s.rendering = true;
    const std::uint64_t frameId = nextFrame_++;
    lock.unlock();

    auto finish = [&](bool sent) {
        std::lock_guard relock(mutex_);
        s.rendering = false;
        // A frame that failed is not retried for the same state (the error went out instead).
        if (kind == FrameKind::Interactive) {
            s.shownVersion = version;
            lastInteractive_ = Clock::now();
        }
        else s.stillVersion = version;
        if (sent) {
            s.inFlight = true;
            s.inFlightFrame = frameId;
        }
    };
    try {
        Scene& scene = sceneFor(state, settings.dataset, settings.timestep, settings.colourBy);

        const double scale = kind == FrameKind::Interactive ? settings.interactiveScale : 1.0;
        const int width = std::max(1, static_cast<int>(std::lround(fullWidth * scale)));
        const int height = std::max(1, static_cast<int>(std::lround(fullHeight * scale)));
        FrameSettings fs;
        fs.culling = parseCullingMode(settings.culling).value_or(CullingMode::Both);
        fs.cellTest = parseCellTestMethod(settings.cellTest).value_or(CellTestMethod::Hzb);
        fs.colourByScalar = !settings.colourBy.empty();
        const auto t0 = Clock::now();
        FrameRenderer& renderer = state.rendererFor(width, height);
        const glyphcast::FrameStats stats = renderer.render(scene, camera, width, height, fs, state.histories[id]);
        const Image image = renderer.read();
        const double renderMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        const auto t1 = Clock::now();
        protocol::FrameHeader header;
        std::vector<std::uint8_t> payload;
        if (kind == FrameKind::Still && settings.stillFormat == protocol::StillFormat::Png) {
            payload = state.encoder->png(image, 1);
            header.codec = protocol::Codec::Png;
        } else {
            payload = state.encoder->jpeg(image, kind == FrameKind::Still ? settings.stillQuality : settings.interactiveQuality,
                                          kind == FrameKind::Still);
            header.codec = protocol::Codec::Jpeg;
        }
        const double encodeMs = std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
        header.frameId = frameId;
        header.cameraSeq = seq;
        header.width = static_cast<std::uint32_t>(width);
        header.height = static_cast<std::uint32_t>(height);
        header.kind = kind;
        header.renderMs = static_cast<float>(renderMs);
        header.encodeMs = static_cast<float>(encodeMs);
        header.payloadBytes = static_cast<std::uint32_t>(payload.size());
        const auto headerBytes = protocol::encodeFrameHeader(header);
        auto message = std::make_shared<std::string>();
        message->reserve(headerBytes.size() + payload.size());
        message->append(reinterpret_cast<const char*>(headerBytes.data()), headerBytes.size());
        message->append(reinterpret_cast<const char*>(payload.data()), payload.size());

        protocol::FrameStats fsJson;
        fsJson.frame = frameId;
        fsJson.renderMs = renderMs;
        fsJson.encodeMs = encodeMs;
        fsJson.bytes = message->size();
        fsJson.particles = stats.particles;
        fsJson.glyphsDrawn = stats.glyphsDrawn();
        fsJson.cellsVisiblePercent = stats.cellsVisiblePercent();
        fsJson.culling = settings.culling;
        {
            std::lock_guard relock(mutex_);
            const auto now = Clock::now();
            renderTimes_.emplace_back(now, renderMs);
            encodeTimes_.emplace_back(now, encodeMs);
            while (renderTimes_.size() > kTimesKept) renderTimes_.pop_front();
            while (encodeTimes_.size() > kTimesKept) encodeTimes_.pop_front();
            ++frames_;
            stills_ += kind == FrameKind::Still;
            bytesSent_ += message->size();
            gpuBytes_ = state.gpuBytes();
        }
        finish(true);
        s.frames(std::move(message));
        s.text(protocol::toJson(fsJson));
    } catch (const std::exception& e) {
        finish(false);
        log("session " + std::to_string(id) + ": frame failed: " + e.what());
        s.text(protocol::toJson(protocol::Error{protocol::ErrorCode::Internal, std::string("rendering failed: ") + e.what()}));
    }
}

} // namespace glyphcast::server
