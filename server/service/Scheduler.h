#pragma once

// Which frame the render thread makes next (RenderService::serve): a session is due when its
// camera or settings changed since its last frame, or when it has been still for the still
// delay without a still frame, or when a load landed while it waited for its timestep; never
// while its last frame is unacknowledged or rendering.
// Sessions are served round-robin; stills and job frames wait while a viewer is moving. Pure
// functions of the state below: no locks, no GL (the service holds its mutex around them).

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>

namespace glyphcast::service {

using SchedulerClock = std::chrono::steady_clock;

// A session's pacing state (RenderService::Session holds it).
struct FramePacing {
    bool haveCamera = false, haveViewport = false;
    // Every change bumps `version`; a frame answers the version it started from.
    std::uint64_t version = 0, shownVersion = 0, stillVersion = 0;
    SchedulerClock::time_point changedAt;
    // When the viewer acknowledged its last frame: the camera has been still for the still
    // delay only once it has been that long since the viewer saw the frame and sent nothing new
    // (a frame that takes longer than the delay to render or to arrive is no pause).
    SchedulerClock::time_point shownAt;
    bool inFlight = false, rendering = false;  // sent and not acknowledged; being rendered
    std::uint64_t inFlightFrame = 0;
    // The timestep asked for is loading (the last frame showed an older one, or none went out):
    // due again once a load lands, and no still until then.
    bool awaitingLoad = false, loadLanded = false;
};

// Due now; else, when it will be (a still), lowers `wakeAt` to that time.
bool frameDue(const FramePacing& s, SchedulerClock::time_point now, std::chrono::milliseconds stillDelay, SchedulerClock::time_point* wakeAt);

// The first due session after `lastServed`, wrapping around (round-robin).
template <class Session>
std::optional<std::uint64_t> nextDue(const std::map<std::uint64_t, std::shared_ptr<Session>>& sessions, std::uint64_t lastServed, SchedulerClock::time_point now,
                                     std::chrono::milliseconds stillDelay, SchedulerClock::time_point* wakeAt) {
    for (auto it = sessions.upper_bound(lastServed); it != sessions.end(); ++it)
        if (frameDue(*it->second, now, stillDelay, wakeAt)) return it->first;
    for (auto it = sessions.begin(); it != sessions.end() && it->first <= lastServed; ++it)
        if (frameDue(*it->second, now, stillDelay, wakeAt)) return it->first;
    return std::nullopt;
}

// When a queued still may start, with no session due: between a viewer's frame and its next
// camera the thread is idle for a network round trip, and a still started there would delay
// that next frame by a whole still, halving the viewer's frame rate. So while a viewer has
// moved within the still delay, stills wait, but never more than `starvation` since the last
// one, so a job keeps going (about a frame a second).
SchedulerClock::time_point stillsHeldUntil(SchedulerClock::time_point lastInteractive, SchedulerClock::time_point lastStill,
                                           std::chrono::milliseconds stillDelay, std::chrono::milliseconds starvation);

} // namespace glyphcast::service