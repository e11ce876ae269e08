#pragma once

// glyphcast-loadtest's clients: N page-like WebSocket viewers against a live server for one
// phase, and what they measured. No Beast here (LoadClient.cpp holds it).

#include "protocol/CameraPath.h"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace glyphcast::tools {

struct LoadTestOptions {
    std::string host = "127.0.0.1", port = "8080", target = "/ws", token;
    int clients = 4;
    double duration = 10.0, warmup = 1.0;
    std::string path = "orbit";
    std::optional<protocol::CameraPath> pathFile;
    int width = 1024, height = 1024;
    double rate = 60.0;
    int quality = 0;
    std::string dataset;
    bool ramp = false;
    double floor = 10.0;
    int maxClients = 256;
    std::string jsonFile;
    std::string url;  // as given
    // The first `players` clients play the data set's trajectory with their camera held still,
    // asking for the next timestep once the frame of the current one came, at most playRate
    // timesteps a second (0: as fast as frames come), looping; the others move their camera.
    int players = 0;
    double playRate = 0;
    // The interactive stream asked for: "jpeg" or "h264" (a server without video sends JPEG);
    // its budget in kbit/s (0: none).
    std::string codec = "jpeg";
    int maxKbps = 0;
    // > 0: the orbit turns this many degrees for each camera sent (frame-locked with --rate 0)
    // instead of 30 degrees a second.
    double degreesPerFrame = 0;
    // > 0: each client reads as if through a link of this many kbit/s: a frame of B bytes is
    // taken (and acknowledged) B * 8 / rate after the one before it at the earliest.
    double throttleKbps = 0;
};


// The p-quantile (0..1) of `v`, interpolated between ranks (the load report's; /api/stats takes
// the nearest rank, ServiceStats.h); 0 for none.
double interpolatedPercentile(std::vector<double> v, double p);

struct ClientResult {
    bool player = false;
    std::uint64_t frames = 0, bytes = 0, superseded = 0, errors = 0;
    std::vector<double> intervalMs;  // between one frame and the next
    // A player's: timesteps shown, and the time from asking for each to its frame.
    std::uint64_t timestepsShown = 0;
    std::vector<double> stepMs;
    std::vector<double> latencyMs, overheadMs;
    std::vector<double> renderMs, encodeMs, frameBytes;  // of each frame, as its header says
    std::vector<double> budgetKbps, linkKbps;            // of each frame, as its stats say (0: none)
    std::uint64_t keyFrames = 0;
    std::map<int, std::uint64_t> codecs;  // frames by header codec number
    std::vector<double> glyphsDrawn, cellsVisiblePercent;  // of each frame, as its stats message says
    std::string firstError;
    double seconds = 0;  // measured span
    std::string renderer, engine;  // what the server's welcome says draws the frames
};


struct Phase {
    int clients = 0;
    std::vector<ClientResult> results;
    double fpsPerClientMedian = 0, fpsTotal = 0;
    double latencyP50 = 0, latencyP95 = 0, latencyP99 = 0, overheadP50 = 0;
    double glyphsP50 = 0, glyphsP95 = 0, cellsP50 = 0, cellsP95 = 0;  // the server's, a frame
    double megabytesPerSecond = 0;
    double bytesPerFrame = 0, renderP50 = 0, encodeP50 = 0;  // interactive frames, from their headers
    double budgetP50 = 0, linkP50 = 0;  // the server's budget and link estimate (kbit/s), from the stats
    std::uint64_t keyFrames = 0, videoFrames = 0, jpegFrames = 0;
    std::uint64_t frames = 0, superseded = 0, errors = 0, starved = 0;
    // By role: the viewers' (moving cameras) frame intervals and latencies, the players'
    // timesteps a second (median of the players) and time from asking to shown.
    int viewers = 0, players = 0;
    double viewerIntervalP50 = 0, viewerIntervalP95 = 0, viewerLatencyP95 = 0;
    double playerTimestepsPerSecond = 0, playerStepP50 = 0, playerStepP95 = 0;
};


// `clients` viewers for options.warmup then options.duration seconds, together.
Phase runPhase(const LoadTestOptions& options, int clients);

} // namespace glyphcast::tools