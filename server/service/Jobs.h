#pragma once

#include "protocol/CameraPath.h"
#include "server/service/RenderService.h"

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <variant>
#include <vector>

namespace glyphcast::service {

struct JobConfig {
    std::filesystem::path directory;              // one folder per job: job.json and its frames
    std::uint64_t maxBytes = 2ull << 30;          // frames on disk, all jobs; the oldest finished go first
    std::size_t maxActive = 8;                    // queued and running; more are refused (503)
    std::size_t maxFrames = 10000;                // per job
    std::size_t maxEnded = 100;                   // ended jobs kept (done, failed, cancelled, empty or not); the oldest go first
    std::function<void(const std::string&)> log;
};

// What a job renders: every camera of a sampled path, into one folder.
struct JobRequest {
    StillRequest still;                // dataset, size, format, quality, culling; camera and timestep per frame
    std::vector<protocol::CameraSample> frames;  // from samplePath
    bool movie = false;  // also an MP4 (H.264) of the frames, movie.mp4 in the job's folder
    double fps = 24.0;   // the movie's frame rate
};

enum class JobState { Queued, Running, Done, Failed, Cancelled };
std::string_view jobStateName(JobState state);

struct JobStatus {
    std::string id;
    JobState state = JobState::Queued;
    std::size_t frames = 0, framesDone = 0;
    std::string dataset;
    int width = 0, height = 0;
    protocol::ImageFormat format = protocol::ImageFormat::Png;
    double elapsedSeconds = 0;   // rendering so far
    double secondsLeft = -1;     // estimated; -1 when unknown
    std::uint64_t bytes = 0;     // frames on disk (and the movie)
    std::string error;           // Failed: why
    bool movie = false;          // an MP4 was asked for
    double fps = 24.0;
    bool movieReady = false;     // movie.mp4 is written whole (the job is done)
    std::uint64_t movieBytes = 0;
};

// As GET /api/jobs/ID answers it (docs/PROTOCOL.md); job.json holds the same and "order".
std::string toJson(const JobStatus& status);
std::string toJson(const std::vector<JobStatus>& jobs);  // {"jobs":[...]}

// Movie jobs: a bounded queue served by one worker thread that sends the frames one at a time
// through RenderService::renderStill, so interactive sessions (served first) never wait for
// more than one job frame. Frames are written to disk as they finish; job.json records the
// state, so a restarted server reports the jobs it did not finish as failed and still serves
// the finished ones.
class JobManager {
public:
    JobManager(RenderService& service, JobConfig config);  // creates the folder; throws std::runtime_error
    ~JobManager();  // cancels the running job (left "failed: server stopped"), joins the worker
    JobManager(const JobManager&) = delete;
    JobManager& operator=(const JobManager&) = delete;

    std::variant<std::string, protocol::Error> submit(JobRequest request);  // the job id, or why not
    // Why a job would be refused whatever it asks (the queue is full, the server stops), before
    // anybody parses or samples its request.
    std::optional<protocol::Error> refusesAll() const;
    std::optional<JobStatus> status(const std::string& id) const;
    std::vector<JobStatus> list() const;  // newest first
    // Frame k of a job, once written.
    std::optional<std::filesystem::path> frame(const std::string& id, std::size_t k) const;
    // The frames written so far, in order (for the archive), with their names in it.
    struct FrameFile {
        std::string name;
        std::filesystem::path path;
        std::uint64_t size = 0;
    };
    std::optional<std::vector<FrameFile>> frameFiles(const std::string& id) const;
    // The job's MP4, once written whole.
    std::optional<std::filesystem::path> movie(const std::string& id) const;
    // DELETE: a queued or running job is cancelled (the frames so far are kept, and the job
    // stays listed); a finished one is deleted with its frames.
    enum class Removal { Unknown, Cancelled, Deleted };
    Removal remove(const std::string& id);

    const JobConfig& config() const { return config_; }

private:
    struct Job;
    void work();
    std::shared_ptr<Job> nextJob();
    std::string renderJob(Job& job);
    std::optional<StillResult> renderFrame(const Job& job, std::size_t k, std::string& failure);
    bool storeFrame(Job& job, std::size_t k, const StillResult& image, std::chrono::steady_clock::time_point started, std::string& failure);
    std::string addToMovie(Job& job, const StillResult& image);  // "" or why the movie failed
    std::string finishMovie(Job& job);
    void endJob(Job& job, const std::string& failure);
    void save(const Job& job) const;  // job.json (under mutex_)
    JobStatus statusOf(const Job& job) const;
    bool makeRoom(std::uint64_t bytes, const std::string& keep);  // evicts finished jobs; under mutex_
    void trimEnded();                            // keeps config_.maxEnded ended jobs; under mutex_
    std::optional<protocol::Error> refusesAllLocked() const;  // under mutex_
    void discard(const std::string& id);         // forgets a job, its folder to the trash; under mutex_
    void emptyTrash();                           // deletes discarded folders (the worker, no lock held)

    RenderService& service_;
    JobConfig config_;
    mutable std::mutex mutex_;
    std::condition_variable wake_;
    bool stopping_ = false;
    std::map<std::string, std::shared_ptr<Job>> jobs_;
    std::vector<std::string> queue_;  // ids, oldest first
    std::vector<std::filesystem::path> trash_;  // discarded job folders, renamed, to delete off the lock
    std::uint64_t bytesUsed_ = 0, nextKey_ = 1;
    int lockFd_ = -1;
    std::thread worker_;
};

} // namespace glyphcast::service