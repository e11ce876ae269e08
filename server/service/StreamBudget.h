#pragma once

// A viewer's stream budget (GL-free, no network): how fast its link carries frames, and how
// a JPEG stream keeps to a budget.
//
// LinkEstimator: how fast a viewer's link carries its frames, from when each frame went out and when it was
// acknowledged (GL-free, no network): the stream's budget follows it, so a slow link gets a
// smaller stream rather than a growing wait.
//
// With one frame in flight, a frame of b bits is acknowledged after d = a + b / L: a the round
// trip and the client's decode (the same for every frame), L the link's rate. A least-squares
// line through the last frames' (b, d) gives both; frames that differ too little in size to
// tell them apart are read with the last round trip found (none yet: 0, so the rate is a lower
// bound). A link whose transfers are a small part of its delays, or whose delays the sizes
// hardly explain (correlation under kMinCorrelation), is not what limits the stream: no rate then.

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>

namespace glyphcast::service {

class LinkEstimator {
public:
    using Clock = std::chrono::steady_clock;
    static constexpr std::size_t kSamples = 24;  // frames the line is fitted through
    static constexpr std::size_t kMinSamples = 6;
    // The least correlation of the frames' sizes and delays a fitted rate is believed with.
    static constexpr double kMinCorrelation = 0.5;

    void sent(std::uint64_t frame, std::size_t bytes, Clock::time_point at);
    // The frame's acknowledgement; one not sent last (or acknowledged already) is ignored.
    void acked(std::uint64_t frame, Clock::time_point at);

    // The link's rate in kbit/s, when the last frames found it limiting their delivery.
    std::optional<double> kbps() const { return rate_; }
    double roundTripMs() const { return roundTripMs_; }  // the last fit's, 0 before one
    std::size_t samples() const { return samples_.size(); }

    // The budget a stream of one frame in flight keeps to on this link, so that a frame's
    // transfer takes about as long as the rest of its round (render, encode, the way back):
    // rate * rest / interval, frames coming every `interval` and acknowledged
    // `delay` after they went out, the next one `rest` after that (interval = rest + delay);
    // half the rate before both are known. A budget of the time the rest takes, not of the
    // whole interval, so a frame that overshoots (and so lengthens the interval) does not earn
    // the next one more. At least a tenth of the rate, and floorKbps where that is under half
    // the rate; `cap` (0: none) the viewer's own maxKbps. 0: no budget.
    int budgetKbps(int cap, int floorKbps = 150) const;
    double restMs() const { return restMs_; }
    double delayMs() const { return delayMs_; }

private:
    struct Sample {
        double kilobits, ms;
    };
    std::optional<double> fit();
    std::deque<Sample> samples_;
    std::optional<double> rate_;
    std::optional<std::uint64_t> pending_;
    std::size_t pendingBytes_ = 0;
    Clock::time_point pendingAt_{}, lastAck_{};
    double restMs_ = 0, delayMs_ = 0;  // smoothed; 0 before one
    double roundTripMs_ = 0;
};

// JPEG's answer to a budget (video's is its rate control): after each interactive frame, its
// quality steps down (to 30 at the least), then its resolution (to a quarter), when the frame
// took more than the budget's share of the time since the one before; back up, resolution
// first, when it took under 60% of it.
struct JpegBudget {
    static constexpr int kLowestQuality = 30;
    static constexpr double kLowestScale = 0.25;
    int quality = 0;     // 0: the session's own interactiveQuality
    double scale = 1.0;  // of the session's interactiveScale
    void update(std::size_t bytes, double intervalMs, int budgetKbps, int ownQuality);
    int qualityFor(int ownQuality) const { return quality > 0 ? std::min(quality, ownQuality) : ownQuality; }
};

} // namespace glyphcast::service
