// JobManager's worker: one job at a time, its frames through the render service's still
// queue, each written to the job's folder as it comes.

#include "server/service/JobInternals.h"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <future>
#include <thread>

namespace glyphcast::service {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

void JobManager::work() {
    while (const std::shared_ptr<Job> job = nextJob()) {
        const std::string failure = renderJob(*job);
        service_.releaseRenderer(job->rendererKey);
        endJob(*job, failure);
    }
}

// The oldest queued job, now running; nullptr once stopping. Deletes discarded folders while
// it waits.
std::shared_ptr<JobManager::Job> JobManager::nextJob() {
    std::unique_lock lock(mutex_);
    for (;;) {
        wake_.wait(lock, [&] { return stopping_ || !queue_.empty() || !trash_.empty(); });
        if (stopping_ || trash_.empty()) break;
        lock.unlock();
        emptyTrash();
        lock.lock();
    }
    if (stopping_) return nullptr;
    std::shared_ptr<Job> job = jobs_.at(queue_.front());
    queue_.erase(queue_.begin());
    job->status.state = JobState::Running;
    save(*job);
    return job;
}

// Every frame of the job, in order, until one fails, the job is cancelled or the server stops;
// returns the failure ("" for none).
std::string JobManager::renderJob(Job& job) {
    std::string failure;
    const auto started = Clock::now();
    for (std::size_t k = 0; k < job.request.frames.size() && failure.empty(); ++k) {
        {
            std::lock_guard lock(mutex_);
            if (job.cancel) break;
            if (stopping_) return "the server stopped before the job finished";
        }
        const std::optional<StillResult> image = renderFrame(job, k, failure);
        if (!image) break;
        if (!image->error.empty()) return "frame " + std::to_string(k) + ": " + image->error;
        if (!storeFrame(job, k, *image, started, failure)) break;
        if (job.request.movie && (failure = addToMovie(job, *image), !failure.empty())) break;
    }
    bool cancelled = false;
    {
        std::lock_guard lock(mutex_);
        cancelled = job.cancel;
    }
    if (failure.empty() && !cancelled && job.request.movie) failure = finishMovie(job);
    job.movie.reset();  // an unfinished movie's file goes with it
    return failure;
}

// Frame k through the render service's still queue (waiting while HTTP stills fill it).
std::optional<StillResult> JobManager::renderFrame(const Job& job, std::size_t k, std::string& failure) {
    StillRequest r = job.request.still;
    r.camera = job.request.frames[k].camera;
    r.timestep = job.request.frames[k].timestep;
    r.rendererKey = job.rendererKey;
    // The job's next timesteps, loaded while this frame waits and renders.
    for (std::size_t j = k + 1; j < job.request.frames.size() && r.upcoming.size() < kPrefetchAhead; ++j) {
        const std::uint64_t t = job.request.frames[j].timestep;
        if (t != r.timestep && std::find(r.upcoming.begin(), r.upcoming.end(), t) == r.upcoming.end()) r.upcoming.push_back(t);
    }
    std::promise<StillResult> promise;
    std::future<StillResult> result = promise.get_future();
    for (;;) {
        const auto refused = service_.renderStill(r, [&promise](StillResult res) { promise.set_value(std::move(res)); });
        if (!refused) return result.get();
        if (refused->code != protocol::ErrorCode::QueueFull) {
            failure = std::string("frame ") + std::to_string(k) + ": " + refused->message;
            return std::nullopt;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));  // HTTP stills fill it; ours is one at a time
        std::lock_guard lock(mutex_);
        if (stopping_) {
            failure = "the server stopped before the job finished";
            return std::nullopt;
        }
    }
}

// Frame k's file written (through a temporary, renamed) and counted; false to stop the job
// (cancelled while the frame rendered, or `failure` set).
bool JobManager::storeFrame(Job& job, std::size_t k, const StillResult& image, std::chrono::steady_clock::time_point started, std::string& failure) {
    const fs::path file = job.dir / frameName(k, job.status.format);
    std::lock_guard lock(mutex_);
    if (job.cancel) return false;  // cancelled (and perhaps deleted) while this frame rendered
    if (!makeRoom(image.bytes.size(), job.status.id)) {
        failure = "the job folder is full (limit " + std::to_string(config_.maxBytes >> 20) + " MiB)";
        return false;
    }
    const fs::path tmp = file.string() + ".tmp";
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(image.bytes.data()), static_cast<std::streamsize>(image.bytes.size()));
    out.close();
    std::error_code ec;
    if (!out || (fs::rename(tmp, file, ec), ec)) {
        failure = "cannot write " + file.string();
        return false;
    }
    bytesUsed_ += image.bytes.size();
    job.status.bytes += image.bytes.size();
    job.status.framesDone = k + 1;
    job.status.elapsedSeconds = std::chrono::duration<double>(Clock::now() - started).count();
    save(job);
    return true;
}

// The frame decoded (the job's PNG or JPEG bytes) into the job's MP4, opened with its first frame.
std::string JobManager::addToMovie(Job& job, const StillResult& image) {
    try {
        const view::Image frame = encode::decodeImage(image.bytes);
        if (!job.movie) job.movie = std::make_unique<encode::MovieWriter>(job.dir / (std::string(kMovieName) + ".tmp"), frame.width, frame.height, job.request.fps);
        job.movie->add(frame);
        return "";
    } catch (const std::exception& e) {
        return std::string("the movie: ") + e.what();
    }
}

// The MP4 flushed, renamed into place and counted.
std::string JobManager::finishMovie(Job& job) {
    if (!job.movie) return "the movie has no frames";
    try {
        job.movie->finish();
    } catch (const std::exception& e) {
        return std::string("the movie: ") + e.what();
    }
    std::error_code ec;
    const fs::path tmp = job.dir / (std::string(kMovieName) + ".tmp"), file = job.dir / kMovieName;
    fs::rename(tmp, file, ec);
    if (ec) return "cannot write " + file.string() + ": " + ec.message();
    const std::uint64_t size = fs::file_size(file, ec);
    std::lock_guard lock(mutex_);
    if (!makeRoom(size, job.status.id)) {
        fs::remove(file, ec);
        return "the job folder is full (limit " + std::to_string(config_.maxBytes >> 20) + " MiB)";
    }
    bytesUsed_ += size;
    job.status.bytes += size;
    job.status.movieBytes = size;
    job.status.movieReady = true;
    save(job);
    return "";
}

void JobManager::endJob(Job& job, const std::string& failure) {
    std::lock_guard lock(mutex_);
    if (!failure.empty()) {
        job.status.state = JobState::Failed;
        job.status.error = failure;
        if (config_.log) config_.log("job " + job.status.id + " failed: " + failure);
    } else if (job.cancel) {
        job.status.state = JobState::Cancelled;
    } else {
        job.status.state = JobState::Done;
    }
    job.request.frames.clear();
    job.request.frames.shrink_to_fit();
    if (jobs_.count(job.status.id)) save(job);
    trimEnded();
}

} // namespace glyphcast::service