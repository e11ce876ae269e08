#include "server/service/Scheduler.h"

#include <algorithm>

namespace glyphcast::service {

bool frameDue(const FramePacing& s, SchedulerClock::time_point now, std::chrono::milliseconds stillDelay, SchedulerClock::time_point* wakeAt) {
    if (!s.haveCamera || !s.haveViewport || s.inFlight || s.rendering) return false;
    if (s.version != s.shownVersion) return true;
    if (s.awaitingLoad) return s.loadLanded;
    if (s.stillVersion != s.version) {
        const auto at = std::max(s.changedAt, s.shownAt) + stillDelay;
        if (now >= at) return true;
        *wakeAt = std::min(*wakeAt, at);
    }
    return false;
}

SchedulerClock::time_point stillsHeldUntil(SchedulerClock::time_point lastInteractive, SchedulerClock::time_point lastStill,
                                           std::chrono::milliseconds stillDelay, std::chrono::milliseconds starvation) {
    return std::min(lastInteractive + stillDelay, lastStill + starvation);
}

} // namespace glyphcast::service