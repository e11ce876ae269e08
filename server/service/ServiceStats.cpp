#include "server/service/ServiceStats.h"

#include <algorithm>
#include <fstream>
#include <vector>

#include <unistd.h>

namespace glyphcast::service {

namespace {

std::uint64_t residentBytes() {
    std::ifstream statm("/proc/self/statm");
    std::uint64_t size = 0, resident = 0;
    statm >> size >> resident;
    return resident * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
}

} // namespace

double percentile(std::vector<double> v, double p) {
    if (v.empty()) return 0.0;
    const auto k = static_cast<std::size_t>(std::clamp(p, 0.0, 1.0) * static_cast<double>(v.size() - 1) + 0.5);
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
}

void ServiceStats::frameSent(Clock::time_point now, double renderMs, double encodeMs, bool still, std::uint64_t bytes, std::uint64_t gpuBytes) {
    renderTimes_.emplace_back(now, renderMs);
    encodeTimes_.emplace_back(now, encodeMs);
    while (renderTimes_.size() > kTimesKept) renderTimes_.pop_front();
    while (encodeTimes_.size() > kTimesKept) encodeTimes_.pop_front();
    ++frames_;
    stills_ += still;
    bytesSent_ += bytes;
    gpuBytes_ = gpuBytes;
}

StatsSnapshot ServiceStats::snapshot(Clock::time_point now, std::size_t sessions) const {
    StatsSnapshot st;
    st.sessions = sessions;
    st.frames = frames_;
    st.stills = stills_;
    st.dropped = dropped_;
    st.bytesSent = bytesSent_;
    st.gpuBytes = gpuBytes_;
    st.videoEncoders = videoEncoders_;
    st.videoEncoderBytes = videoEncoderBytes_;
    st.keyFrames = keyFrames_;
    st.hostBytes = residentBytes();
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

} // namespace glyphcast::service