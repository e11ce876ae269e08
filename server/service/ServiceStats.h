#pragma once

// What GET /api/stats reports: frames, stills and superseded frames counted, render and encode
// times of the last kTimesKept frames (percentiles) and the frame rate over the last 5 s, bytes
// sent. Not locked: the owner (RenderService) holds its own mutex around every call.

#include <chrono>
#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

namespace glyphcast::service {

struct StatsSnapshot {
    std::size_t sessions = 0;
    std::uint64_t frames = 0, stills = 0, dropped = 0;
    double fps = 0;  // frames per second over the last 5 s, all sessions
    double renderP50 = 0, renderP95 = 0, renderP99 = 0;
    double encodeP50 = 0, encodeP95 = 0, encodeP99 = 0;
    std::uint64_t bytesSent = 0;
    std::uint64_t hostBytes = 0;  // resident set
    std::uint64_t gpuBytes = 0;   // scenes, the shared frame buffers, every view's history
    // The sessions' video encoders (VideoEncoder::memoryBytes), and how many; key frames sent.
    std::uint64_t videoEncoderBytes = 0, keyFrames = 0;
    std::size_t videoEncoders = 0;
    // The timestep cache (TimestepCache::Stats): its budget and what it holds, its loads.
    std::uint64_t cacheBudgetBytes = 0, cacheBytes = 0, cacheLoads = 0, cacheFailedLoads = 0, cacheEvictions = 0, cacheHits = 0, cacheMisses = 0;
    std::uint64_t cacheKeptLayouts = 0;
    std::size_t cacheEntries = 0, cacheLoading = 0;
    double cacheLoadMsMean = 0;
    // On MPI ranks (server/ranks): each rank's part of the frames (the last kTimesKept), and the
    // composite's cost on rank 0. Empty on one process.
    struct Rank {
        int rank = 0;
        std::uint64_t particles = 0;
        double renderP50 = 0, renderP95 = 0, readP50 = 0, compositeP50 = 0, glyphsP50 = 0;
    };
    std::vector<Rank> ranks;
    double compositeP50 = 0, compositeP95 = 0, shadeP50 = 0;
    std::uint64_t compositeBytesP50 = 0;
};

class ServiceStats {
public:
    using Clock = std::chrono::steady_clock;
    static constexpr std::size_t kTimesKept = 2000;

    void frameSent(Clock::time_point now, double renderMs, double encodeMs, bool still, std::uint64_t bytes, std::uint64_t gpuBytes);
    void superseded() { ++dropped_; }  // a frame for a state that changed before it went out
    void gpuBytesNow(std::uint64_t gpuBytes) { gpuBytes_ = gpuBytes; }  // after histories were freed
    void videoEncodersNow(std::size_t count, std::uint64_t bytes) {
        videoEncoders_ = count;
        videoEncoderBytes_ = bytes;
    }
    void keyFrameSent() { ++keyFrames_; }
    // `sessions` as given; host bytes read now.
    StatsSnapshot snapshot(Clock::time_point now, std::size_t sessions) const;

private:
    std::deque<std::pair<Clock::time_point, double>> renderTimes_, encodeTimes_;
    std::uint64_t frames_ = 0, stills_ = 0, dropped_ = 0, bytesSent_ = 0, gpuBytes_ = 0, videoEncoderBytes_ = 0, keyFrames_ = 0;
    std::size_t videoEncoders_ = 0;
};

// The p-quantile (0..1) of `v`, nearest rank; 0 for none.
double percentile(std::vector<double> v, double p);

} // namespace glyphcast::service