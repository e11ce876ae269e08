#include "server/service/StreamBudget.h"

#include <algorithm>
#include <cmath>

namespace glyphcast::service {

namespace {
// An exponential mean: a quarter of the newest.
double smoothed(double mean, double sample) { return mean > 0 ? 0.75 * mean + 0.25 * sample : sample; }
} // namespace

void LinkEstimator::sent(std::uint64_t frame, std::size_t bytes, Clock::time_point at) {
    // From the last acknowledgement to this frame: its render and encode, and the viewer's
    // camera on its way; a pause (a viewer that stopped moving) counts as 2 s at most.
    if (lastAck_ != Clock::time_point{} && !pending_) restMs_ = smoothed(restMs_, std::clamp(std::chrono::duration<double, std::milli>(at - lastAck_).count(), 0.0, 2000.0));
    pending_ = frame;
    pendingBytes_ = bytes;
    pendingAt_ = at;
}

void LinkEstimator::acked(std::uint64_t frame, Clock::time_point at) {
    if (!pending_ || *pending_ != frame) return;
    pending_.reset();
    const double ms = std::chrono::duration<double, std::milli>(at - pendingAt_).count();
    if (ms < 0) return;
    lastAck_ = at;
    delayMs_ = smoothed(delayMs_, ms);
    samples_.push_back({static_cast<double>(pendingBytes_) * 8.0 / 1000.0, ms});
    if (samples_.size() > kSamples) samples_.pop_front();
    rate_ = fit();
}

std::optional<double> LinkEstimator::fit() {
    if (samples_.size() < kMinSamples) return std::nullopt;
    const double n = static_cast<double>(samples_.size());
    double sb = 0, sd = 0;
    for (const Sample& s : samples_) {
        sb += s.kilobits;
        sd += s.ms;
    }
    const double mb = sb / n, md = sd / n;
    double vb = 0, vd = 0, cbd = 0;
    for (const Sample& s : samples_) {
        vb += (s.kilobits - mb) * (s.kilobits - mb);
        vd += (s.ms - md) * (s.ms - md);
        cbd += (s.kilobits - mb) * (s.ms - md);
    }
    // ms a kilobit: the fitted slope where the sizes spread enough to show one (a tenth of their
    // mean), else the mean delay less the last round trip found, over the mean size.
    double slope = -1;
    if (mb > 0 && std::sqrt(vb / n) > 0.1 * mb) {
        if (cbd <= 0) return std::nullopt;  // bigger frames no slower: not the link
        // Sizes that explain little of the delays (a busy server's, a noisy network's) say nothing
        // of the link: a slow link's delays follow the frames' sizes closely (r near 1).
        if (cbd < kMinCorrelation * std::sqrt(vb * vd)) return std::nullopt;
        slope = cbd / vb;
        const double intercept = md - slope * mb;
        if (intercept >= 0) roundTripMs_ = intercept;
        else slope = sd > 0 ? md / mb : -1;  // through the origin: a lower bound of the rate
    } else if (mb > 0) {
        slope = std::max(0.0, md - roundTripMs_) / mb;
    }
    if (!(slope > 0)) return std::nullopt;
    // Not limiting: the frames' transfers are under a tenth of their delays, or under 2 ms.
    const double transferMs = slope * mb;
    if (transferMs < 2.0 || transferMs < 0.1 * md) return std::nullopt;
    return 1000.0 / slope;  // kbit/s
}

int LinkEstimator::budgetKbps(int cap, int floorKbps) const {
    int budget = cap;
    if (rate_) {
        double share = 0.5;
        if (restMs_ > 0 && delayMs_ > 0) share = std::clamp(restMs_ / (restMs_ + delayMs_), 0.1, 1.0);
        // The floor keeps a budget of a few hundred bytes a frame from starving the picture,
        // but never asks more than half of a link slower than it.
        const double floor = std::min(static_cast<double>(floorKbps), *rate_ / 2.0);
        const int link = static_cast<int>(std::lround(std::max(floor, *rate_ * share)));
        budget = cap > 0 ? std::min(cap, link) : link;
    }
    return budget;
}

void JpegBudget::update(std::size_t bytes, double intervalMs, int budgetKbps, int ownQuality) {
    if (budgetKbps <= 0) {
        quality = 0;
        scale = 1.0;
        return;
    }
    if (quality <= 0) quality = ownQuality;
    const double share = budgetKbps * std::max(intervalMs, 1.0) / 8.0;  // bytes: kbit/s times ms is bits
    const double b = static_cast<double>(bytes);
    if (b > 1.1 * share) {
        if (quality > kLowestQuality) quality = std::max(kLowestQuality, quality - 10);
        else scale = std::max(kLowestScale, scale * 0.8);
    } else if (b < 0.6 * share) {
        if (scale < 1.0) scale = std::min(1.0, scale * 1.25);
        else quality = std::min(ownQuality, quality + 5);
    }
}

} // namespace glyphcast::service
