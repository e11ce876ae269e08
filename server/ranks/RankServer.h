#pragma once

// glyphcast-server on MPI ranks (docs/DISTRIBUTED.md). Rank 0 serves HTTP and WebSocket as one
// process does, and draws every frame through a RankLink: the frame's order goes to every other
// rank (one broadcast), each rank renders its part of the data with its own culling history,
// and IceT composites the G-buffers onto rank 0, which shades and encodes. The other ranks run
// runRankWorker: a loop that takes the orders and draws them. The ranks load each timestep
// together, each reading its share of the rows (ShareLoads, on threads and a communicator of
// their own).

#include "renderer/dist/RankRenderer.h"
#include "renderer/dist/Ranks.h"
#include "server/service/FrameDraw.h"
#include "server/service/RenderService.h"

#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace glyphcast::ranks {

class ShareLoads;

// What every rank's service needs on ranks: each data set's source cut to the rank's region
// (with `loads`, every timestep read in shares by the ranks together; without, read whole by
// each rank: dist::RegionSource), and the GPU of its local rank.
void configureForRanks(service::ServiceConfig& config, const dist::Ranks& ranks, ShareLoads* loads);

class RankLink : public service::FrameDraw {
public:
    // `sharedOccluders`: the ranks cull for each other (dist::OccluderShare); the workers must
    // be told the same.
    RankLink(dist::Ranks& ranks, bool sharedOccluders);
    ~RankLink() override;

    gl::FrameStats draw(gl::FrameRenderer& renderer, gl::Scene& scene, const service::FrameOrder& order, gl::ViewHistory& history) override;
    std::uint64_t globalIdAt(int x, int y) const override;
    std::optional<protocol::PickResult> describe(int rank, const service::FrameKey& key, std::uint32_t index) override;
    void forget(const service::ViewOf& view) override;
    void fillStats(service::StatsSnapshot& stats) const override;

    // Ends the other ranks' loops: after the render thread stopped (it made the last MPI call).
    void stop();

private:
    dist::Ranks& ranks_;
    bool sharedOccluders_;
    std::unique_ptr<dist::RankRenderer> ranker_;  // made on the render thread with its first frame
    bool stopped_ = false;
    // The last kTimesKept frames: per rank, its render and read times and glyphs; rank 0's
    // composite, shade and IceT bytes. Read by fillStats on any thread.
    struct FrameTimes {
        std::vector<double> render, read, composite, glyphs;
        double shade = 0, compositeTotal = 0;
        std::uint64_t bytes = 0;
    };
    mutable std::mutex mutex_;
    std::deque<FrameTimes> frames_;
    std::vector<std::uint64_t> particles_;  // each rank's part of the last frame's timestep
};

// The loop of a rank other than 0, until rank 0's stop(): the same data sets as rank 0 (each
// cut to this rank's region), and every frame rank 0 orders. Returns the process's exit status.
int runRankWorker(service::ServiceConfig config, dist::Ranks& ranks, bool sharedOccluders);

} // namespace glyphcast::ranks
