#pragma once

#include "protocol/Camera.h"
#include "protocol/Messages.h"
#include "renderer/data/CellGrid.h"
#include "renderer/data/Quantize.h"
#include "renderer/gl/EglContext.h"
#include "server/encode/ImageFile.h"
#include "server/service/TimestepCache.h"
#include "server/service/Scheduler.h"
#include "server/service/SessionSettings.h"
#include "server/service/ServiceStats.h"

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace glyphcast::gl {
class Scene;
}
namespace glyphcast::view {
struct Image;
}

namespace glyphcast::service {

struct EncodedImage;  // FrameMessage.h
class FrameDraw;      // FrameDraw.h

struct ServiceConfig {
    std::vector<DatasetSpec> datasets;
    int eglDevice = -1;
    int eglHardwareIndex = -1;  // EglOptions::hardwareIndex (an MPI rank's local rank)
    protocol::Limits limits;
    std::chrono::milliseconds stillDelay{300};  // camera still this long: one full-quality frame
    // An HTTP still that waited this long in the queue is answered 503 (Retry-After) instead of
    // rendered late; job frames wait as long as it takes.
    std::chrono::milliseconds stillQueueWait{60000};
    std::size_t maxSessions = 16;
    std::uint64_t cacheBytes = 0;  // the timestep cache's budget (TimestepCache); 0: its default
    unsigned loaders = 2;          // loader threads
    std::chrono::milliseconds poll{1000};  // how often growing files are looked at; 0: never
    data::GridSpec grid;
    data::PositionStorage positions = data::PositionStorage::Float;
    // The engine (gl::FrameRenderer): Auto resolves by the EGL device (cpu on a software
    // rasteriser), and with cpu the cache holds scenes on the host with their trees.
    protocol::RendererKind renderer = protocol::RendererKind::Gl;
    unsigned cpuThreads = 0;  // the CPU renderer's ray casting threads (0: every core)
    bool keepLayouts = true;  // TimestepCacheConfig's
    std::function<void(const std::string&)> log;  // progress and errors, from any thread
    std::function<void(const FrameKey&)> beforeLoad;  // TimestepCacheConfig's (tests)
    // On MPI ranks (server/ranks): how frames are drawn, and each data set's source wrapped to
    // the rank's part (TimestepCacheConfig::wrapSource). Null: this process draws everything.
    std::shared_ptr<FrameDraw> draw;
    std::function<std::unique_ptr<data::ParticleSource>(std::unique_ptr<data::ParticleSource>)> wrapSource;
};

// The timestep cache and the GL context a service's config asks for (what every rank of a
// server on MPI ranks makes alike, server/ranks).
TimestepCacheConfig cacheConfigOf(const ServiceConfig& config);
gl::EglOptions eglOptionsOf(const ServiceConfig& config);

// One image rendered off the interactive path: an HTTP still or a frame of a job.
struct StillRequest {
    std::size_t dataset = 0;
    std::uint64_t timestep = 0;
    std::string colourBy;
    protocol::ColourMap colourMap = protocol::ColourMap::Viridis;
    protocol::ColourRange colourRange;  // automatic: the timestep's own
    std::vector<std::string> hiddenTypes;  // type names not drawn
    protocol::Clip clip;                   // world coordinates
    bool ambientOcclusion = false;
    protocol::TypeLook look;
    bool outline = false;
    protocol::CullingMode culling = protocol::CullingMode::Both;
    protocol::CellTestMethod cellTest = protocol::CellTestMethod::Hzb;
    protocol::Camera camera;
    int width = 1024, height = 1024;
    protocol::ImageFormat format = protocol::ImageFormat::Png;
    int quality = 95;  // JPEG
    // Timesteps the next stills of this renderer key will show (a job's), loaded ahead.
    std::vector<std::uint64_t> upcoming;
    // Frames with the same nonzero key share one renderer, so a job's frames carry their
    // occluders from one to the next; 0: the renderer shared by one-off stills.
    std::uint64_t rendererKey = 0;
};

struct StillResult {
    std::vector<std::uint8_t> bytes;  // the encoded file
    protocol::ImageFormat format = protocol::ImageFormat::Png;
    int width = 0, height = 0;
    double renderMs = 0, encodeMs = 0;
    std::string error;  // non-empty: rendering failed (bytes empty)
    std::optional<protocol::Error> refusal;  // not rendered: it waited past stillQueueWait
};


// How far ahead of a playing viewer timesteps are loaded (the budget permitting).
inline constexpr std::size_t kPrefetchAhead = 4;

// Rendering for every connected session, on one thread that owns the GL context and the data.
// Sessions post what they want (camera, viewport, settings) from any thread; the render thread
// serves them round-robin, latest camera wins, at most one frame in flight per session until
// the client acknowledges it, and nothing is rendered when nothing changed. While the camera
// moves a session gets JPEG at its interactive quality and resolution scale; once it has been
// still for stillDelay, one full-resolution still (PNG or high-quality JPEG).
// Timesteps load on the cache's loader threads: a session whose timestep is not ready keeps
// seeing the last one it was shown (told {"type":"timestep","state":"loading"}), and no other
// session waits for it.
// Frames and text go out through the session's sinks, called on the render thread: they must
// not block (the network layer posts them to its own executor).
class RenderService {
public:
    using FrameSink = std::function<void(std::shared_ptr<const std::string> message)>;
    using TextSink = std::function<void(std::string message)>;
    using Clock = std::chrono::steady_clock;

    // Starts the render thread, creates the GL context and loads every data set (frame 0);
    // returns when all are ready. Throws std::runtime_error naming what failed.
    explicit RenderService(ServiceConfig config);
    ~RenderService();  // stop()
    RenderService(const RenderService&) = delete;
    RenderService& operator=(const RenderService&) = delete;

    // Stops the render thread; sessions get nothing more. Idempotent.
    void stop();

    // nullopt when the server is full (maxSessions) or stopping.
    std::optional<std::uint64_t> openSession(FrameSink frames, TextSink text);
    void closeSession(std::uint64_t session);

    // Handles one parsed client message of an authenticated session: an Error to send back when
    // it cannot be applied (unknown data set, ...), else nullopt. Hello and ping are the
    // network layer's. A pick is answered on the render thread, before the next frame, by a
    // {"type":"pick"} text (at most kMaxQueuedPicks wait a session; more are refused).
    static constexpr std::size_t kMaxQueuedPicks = 4;
    std::optional<protocol::Error> apply(std::uint64_t session, const protocol::ClientMessage& message);

    // Queues a still; `done` is called once, on the render thread, with the image or the
    // failure. Interactive sessions come first: a still renders only when no session is due,
    // and while a viewer is moving (an interactive frame within the still delay) at most one
    // still a second.
    // Refuses, and then never calls `done`: BadRequest (unknown data set, timestep or column,
    // bad size, bad camera) or QueueFull (kMaxQueuedStills waiting, or shutting down).
    static constexpr std::size_t kMaxQueuedStills = 64;
    [[nodiscard]] std::optional<protocol::Error> renderStill(StillRequest request, std::function<void(StillResult)> done);
    // Frees the renderer of a key (a finished job). Any thread.
    void releaseRenderer(std::uint64_t rendererKey);
    std::size_t queuedStills() const;

    protocol::Welcome welcome(std::uint64_t session) const;
    std::vector<protocol::DatasetInfo> datasets() const;
    std::string rendererName() const;
    // The engine drawing the frames once started: "cpu" or "gl".
    std::string engineName() const;
    const ServiceConfig& config() const { return config_; }

    using Stats = StatsSnapshot;
    Stats stats() const;

private:
    struct Session;
    struct RenderState;  // render thread only: GL context, scene cache, renderer pool, encoder
    struct FrameJob;     // one session's frame: what it renders, from a snapshot of the session
    void run(std::promise<void>* ready);
    void startUp(RenderState& state);
    void serve(RenderState& state);
    void answerUnservedStills();
    // The first due session after the one served last, wrapping around (under mutex_).
    std::optional<std::uint64_t> nextSession(Clock::time_point now, Clock::time_point* wakeAt) const;
    void renderOne(RenderState& state, std::uint64_t id);
    // Answers the oldest pick of a session that has one (under mutex_: whether any does).
    std::optional<std::uint64_t> sessionWithPick() const;
    void servePick(RenderState& state, std::uint64_t id);
    void sendFrame(RenderState& state, Session& s, const FrameJob& job);
    EncodedImage encodeVideo(RenderState& state, const FrameJob& job, const view::Image& image, int maxKbps);
    void finishFrame(Session& s, const FrameJob& job, bool sent);
    void skipFrame(Session& s, const FrameJob& job, bool loading);
    void markAwaiting(Session& s, bool loading);
    std::string datasetName(std::size_t dataset) const;
    void renderQueuedStill(RenderState& state);
    // What sessions and stills show now and next, for the cache (under mutex_).
    void collectWants(std::vector<FrameKey>& now, std::vector<FrameKey>& next) const;
    // Loads landed or data sets changed: waiting sessions due, new data set lists sent.
    void takeDataChanges(RenderState& state);
    StillResult renderStillNow(RenderState& state, const StillRequest& r);
    struct QueuedStill {
        StillRequest request;
        std::function<void(StillResult)> done;
        Clock::time_point queued;
    };
    std::deque<QueuedStill> stillQueue_;
    Clock::time_point lastInteractive_{}, lastStill_{};  // when the last interactive frame / still was rendered
    std::vector<std::uint64_t> releasedRenderers_;
    bool dataChanged_ = false;  // the cache's callback: a load landed or a data set changed
    std::uint64_t infosVersion_ = 0;
    void log(const std::string& line) const;

    ServiceConfig config_;
    mutable std::mutex mutex_;
    std::condition_variable wake_;
    bool stopping_ = false;
    std::map<std::uint64_t, std::shared_ptr<Session>> sessions_;
    std::vector<std::uint64_t> closed_;  // sessions whose renderers the render thread frees
    std::uint64_t nextSession_ = 1, lastServed_ = 0, nextFrame_ = 1;
    std::vector<protocol::DatasetInfo> datasetInfo_;
    std::string renderer_, engine_;
    ServiceStats stats_;  // under mutex_
    const TimestepCache* cache_ = nullptr;  // under mutex_: the render thread's, while it runs
    std::thread thread_;
};

} // namespace glyphcast::service