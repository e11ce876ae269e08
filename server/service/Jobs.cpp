#include "server/service/Jobs.h"
#include "server/service/JobInternals.h"

#include <boost/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <future>
#include <random>
#include <sstream>

namespace glyphcast::service {
namespace {

namespace json = boost::json;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string newJobId() {
    std::random_device random;
    char id[17];
    std::snprintf(id, sizeof id, "%08x%08x", random(), random());
    return id;
}

std::optional<JobState> parseJobState(std::string_view s) {
    for (JobState st : {JobState::Queued, JobState::Running, JobState::Done, JobState::Failed, JobState::Cancelled})
        if (jobStateName(st) == s) return st;
    return std::nullopt;
}

bool finished(JobState s) { return s == JobState::Done || s == JobState::Failed || s == JobState::Cancelled; }

json::object statusObject(const JobStatus& s) {
    json::object o{{"id", s.id},
                   {"state", jobStateName(s.state)},
                   {"frames", s.frames},
                   {"frames_done", s.framesDone},
                   {"progress", s.frames ? static_cast<double>(s.framesDone) / static_cast<double>(s.frames) : 0.0},
                   {"dataset", s.dataset},
                   {"width", s.width},
                   {"height", s.height},
                   {"format", protocol::imageExtension(s.format)},
                   {"elapsed_s", s.elapsedSeconds},
                   {"bytes", s.bytes}};
    if (s.secondsLeft >= 0) o["seconds_left"] = s.secondsLeft;
    else o["seconds_left"] = nullptr;
    if (!s.error.empty()) o["error"] = s.error;
    if (s.movie) o["movie"] = json::object{{"format", "mp4"}, {"fps", s.fps}, {"ready", s.movieReady}, {"bytes", s.movieBytes}};
    else o["movie"] = nullptr;
    return o;
}

} // namespace

std::string_view jobStateName(JobState state) {
    switch (state) {
    case JobState::Queued: return "queued";
    case JobState::Running: return "running";
    case JobState::Done: return "done";
    case JobState::Failed: return "failed";
    case JobState::Cancelled: return "cancelled";
    }
    return "unknown";
}

std::string toJson(const JobStatus& status) { return json::serialize(statusObject(status)); }

std::string toJson(const std::vector<JobStatus>& jobs) {
    json::array a;
    for (const JobStatus& s : jobs) a.push_back(statusObject(s));
    return json::serialize(json::object{{"jobs", std::move(a)}});
}


JobManager::JobManager(RenderService& service, JobConfig config) : service_(service), config_(std::move(config)) {
    std::error_code ec;
    fs::create_directories(config_.directory, ec);
    if (ec || !fs::is_directory(config_.directory)) throw std::runtime_error("job folder " + config_.directory.string() + ": cannot create it");
    // One server per folder: a second would fail the first one's running jobs as "unfinished".
    lockFd_ = ::open((config_.directory / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
    if (lockFd_ < 0 || ::flock(lockFd_, LOCK_EX | LOCK_NB) != 0) {
        if (lockFd_ >= 0) ::close(lockFd_);
        throw std::runtime_error("job folder " + config_.directory.string() + " is in use by another glyphcast-server (give this one its own --jobs-dir)");
    }
    // Jobs of an earlier run: finished ones are served again, unfinished ones are failed.
    std::vector<std::shared_ptr<Job>> found;
    for (const fs::directory_entry& entry : fs::directory_iterator(config_.directory, ec)) {
        const fs::path manifest = entry.path() / "job.json";
        if (!entry.is_directory() || entry.path().filename().string().starts_with(".trash-") || !fs::exists(manifest)) continue;
        std::ifstream in(manifest);
        std::stringstream text;
        text << in.rdbuf();
        boost::system::error_code jsonError;
        const json::value v = json::parse(text.str(), jsonError);
        const json::object* o = v.if_object();
        auto job = std::make_shared<Job>();
        try {
            if (jsonError || !o) throw std::runtime_error("not a JSON object");
            JobStatus& st = job->status;
            st.id = std::string(o->at("id").as_string());
            if (st.id != entry.path().filename().string()) throw std::runtime_error("id does not match its folder");
            st.state = parseJobState(o->at("state").as_string()).value_or(JobState::Failed);
            st.frames = json::value_to<std::size_t>(o->at("frames"));
            st.framesDone = json::value_to<std::size_t>(o->at("frames_done"));
            st.dataset = std::string(o->at("dataset").as_string());
            st.width = json::value_to<int>(o->at("width"));
            st.height = json::value_to<int>(o->at("height"));
            st.format = protocol::parseImageFormat(o->at("format").as_string()).value_or(protocol::ImageFormat::Png);
            st.elapsedSeconds = o->at("elapsed_s").to_number<double>();
            if (const auto* e = o->if_contains("error"); e && e->is_string()) st.error = std::string(e->as_string());
            if (const auto* m = o->if_contains("movie"); m && m->is_object()) {
                st.movie = true;
                st.fps = m->as_object().at("fps").to_number<double>();
            }
            job->order = json::value_to<std::uint64_t>(o->at("order"));
        } catch (const std::exception& e) {
            if (config_.log) config_.log("job folder " + entry.path().string() + ": unreadable job.json (" + e.what() + "), ignored");
            continue;
        }
        job->dir = entry.path();
        JobStatus& st = job->status;
        // Only the frames that are on disk count.
        std::size_t onDisk = 0;
        while (onDisk < st.framesDone && fs::is_regular_file(job->dir / frameName(onDisk, st.format))) {
            st.bytes += fs::file_size(job->dir / frameName(onDisk, st.format), ec);
            ++onDisk;
        }
        st.framesDone = onDisk;
        if (st.movie && st.state == JobState::Done && fs::is_regular_file(job->dir / kMovieName)) {
            st.movieReady = true;
            st.movieBytes = fs::file_size(job->dir / kMovieName, ec);
            st.bytes += st.movieBytes;
        }
        if (!finished(st.state)) {
            st.state = JobState::Failed;
            st.error = "the server stopped before the job finished (" + std::to_string(onDisk) + " of " + std::to_string(st.frames) + " frames)";
        }
        found.push_back(job);
    }
    std::lock_guard lock(mutex_);
    for (auto& job : found) {
        nextKey_ = std::max(nextKey_, job->order + 1);
        bytesUsed_ += job->status.bytes;
        save(*job);
        jobs_[job->status.id] = job;
    }
    if (config_.log && !found.empty()) config_.log("jobs: " + std::to_string(found.size()) + " from an earlier run in " + config_.directory.string());
    // Trash an earlier run did not get to delete.
    for (const fs::directory_entry& entry : fs::directory_iterator(config_.directory, ec))
        if (entry.is_directory() && entry.path().filename().string().starts_with(".trash-")) trash_.push_back(entry.path());
    trimEnded();
    worker_ = std::thread([this] { work(); });
}

JobManager::~JobManager() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
    }
    wake_.notify_all();
    if (worker_.joinable()) worker_.join();
    emptyTrash();
    ::close(lockFd_);
}

void JobManager::save(const Job& job) const {
    json::object o = statusObject(job.status);
    o["order"] = job.order;
    // Written whole, then renamed: a crash leaves the old manifest or the new one.
    const fs::path tmp = job.dir / "job.json.tmp";
    {
        std::ofstream out(tmp, std::ios::trunc);
        out << json::serialize(o) << '\n';
    }
    std::error_code ec;
    fs::rename(tmp, job.dir / "job.json", ec);
}

JobStatus JobManager::statusOf(const Job& job) const {
    JobStatus st = job.status;
    if (st.state == JobState::Running && st.framesDone > 0)
        st.secondsLeft = st.elapsedSeconds / static_cast<double>(st.framesDone) * static_cast<double>(st.frames - st.framesDone);
    else if (st.state == JobState::Done) st.secondsLeft = 0;
    return st;
}

std::variant<std::string, protocol::Error> JobManager::submit(JobRequest request) {
    if (request.frames.empty() || request.frames.size() > config_.maxFrames)
        return protocol::Error{protocol::ErrorCode::BadRequest, "a job renders 1.." + std::to_string(config_.maxFrames) + " frames"};
    const std::vector<protocol::DatasetInfo> datasets = service_.datasets();
    if (request.still.dataset >= datasets.size()) return protocol::Error{protocol::ErrorCode::UnknownDataset, "no such data set"};
    for (const protocol::CameraSample& s : request.frames)
        if (s.timestep >= datasets[request.still.dataset].timesteps)
            return protocol::Error{protocol::ErrorCode::BadRequest, "the path asks for timestep " + std::to_string(s.timestep) + " of \"" + datasets[request.still.dataset].name +
                                                      "\", which has " + std::to_string(datasets[request.still.dataset].timesteps)};
    auto job = std::make_shared<Job>();
    job->status.frames = request.frames.size();
    job->status.dataset = datasets[request.still.dataset].name;
    job->status.width = request.still.width;
    job->status.height = request.still.height;
    job->status.format = request.still.format;
    job->status.movie = request.movie;
    job->status.fps = request.fps;
    if (request.movie && !encode::movieWriterAvailable())
        return protocol::Error{protocol::ErrorCode::BadRequest, "this server was built without MP4 movies (libavcodec with libx264); ask for the frames alone"};
    job->request = std::move(request);
    std::lock_guard lock(mutex_);
    if (auto refusal = refusesAllLocked()) return *refusal;
    do job->status.id = newJobId();
    while (jobs_.count(job->status.id));
    job->dir = config_.directory / job->status.id;
    std::error_code ec;
    fs::create_directory(job->dir, ec);
    if (ec) return protocol::Error{protocol::ErrorCode::Internal, "cannot create the job's folder: " + ec.message()};
    job->order = nextKey_++;
    job->rendererKey = job->order;
    save(*job);
    jobs_[job->status.id] = job;
    queue_.push_back(job->status.id);
    wake_.notify_all();
    return job->status.id;
}

std::optional<protocol::Error> JobManager::refusesAll() const {
    std::lock_guard lock(mutex_);
    return refusesAllLocked();
}

std::optional<protocol::Error> JobManager::refusesAllLocked() const {
    if (stopping_) return protocol::Error{protocol::ErrorCode::Unavailable, "the server is shutting down"};
    std::size_t active = 0;
    for (const auto& [id, j] : jobs_) active += !finished(j->status.state);
    if (active >= config_.maxActive)
        return protocol::Error{protocol::ErrorCode::QueueFull, "the job queue is full (" + std::to_string(config_.maxActive) + " jobs queued or running); try again later"};
    return std::nullopt;
}

std::optional<JobStatus> JobManager::status(const std::string& id) const {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return std::nullopt;
    return statusOf(*it->second);
}

std::vector<JobStatus> JobManager::list() const {
    std::lock_guard lock(mutex_);
    std::vector<std::pair<std::uint64_t, JobStatus>> all;
    for (const auto& [id, job] : jobs_) all.emplace_back(job->order, statusOf(*job));
    std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    std::vector<JobStatus> out;
    for (auto& [order, st] : all) out.push_back(std::move(st));
    return out;
}

std::optional<fs::path> JobManager::frame(const std::string& id, std::size_t k) const {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end() || k >= it->second->status.framesDone) return std::nullopt;
    return it->second->dir / frameName(k, it->second->status.format);
}

std::optional<std::vector<JobManager::FrameFile>> JobManager::frameFiles(const std::string& id) const {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return std::nullopt;
    std::vector<FrameFile> files;
    const Job& job = *it->second;
    for (std::size_t k = 0; k < job.status.framesDone; ++k) {
        const std::string name = frameName(k, job.status.format);
        std::error_code ec;
        const std::uint64_t size = fs::file_size(job.dir / name, ec);
        if (ec) break;
        files.push_back({job.status.id + "/" + name, job.dir / name, size});
    }
    return files;
}

std::optional<fs::path> JobManager::movie(const std::string& id) const {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end() || !it->second->status.movieReady) return std::nullopt;
    return it->second->dir / kMovieName;
}

JobManager::Removal JobManager::remove(const std::string& id) {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return Removal::Unknown;
    Job& job = *it->second;
    if (!finished(job.status.state)) {
        job.cancel = true;  // a running job stops at its next frame
        job.status.state = JobState::Cancelled;
        queue_.erase(std::remove(queue_.begin(), queue_.end(), id), queue_.end());
        save(job);
        trimEnded();
        return Removal::Cancelled;
    }
    discard(id);
    return Removal::Deleted;
}

bool JobManager::makeRoom(std::uint64_t bytes, const std::string& keep) {
    while (bytesUsed_ + bytes > config_.maxBytes) {
        std::shared_ptr<Job> oldest;
        for (const auto& [id, job] : jobs_)
            if (id != keep && finished(job->status.state) && job->status.bytes > 0 && (!oldest || job->order < oldest->order)) oldest = job;
        if (!oldest) return false;
        if (config_.log) config_.log("jobs: deleting job " + oldest->status.id + " to make room");
        discard(oldest->status.id);
    }
    return true;
}

void JobManager::trimEnded() {
    std::vector<std::pair<std::uint64_t, std::string>> ended;
    for (const auto& [id, job] : jobs_)
        if (finished(job->status.state)) ended.emplace_back(job->order, id);
    if (ended.size() <= config_.maxEnded) return;
    std::sort(ended.begin(), ended.end());
    for (std::size_t k = 0; k + config_.maxEnded < ended.size(); ++k) discard(ended[k].second);
}

void JobManager::discard(const std::string& id) {
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return;
    const Job& job = *it->second;
    // A rename is one quick call: the folder leaves the listing now, and the worker deletes it
    // (remove_all of thousands of frames has no place on a network thread or under the lock).
    const fs::path trash = config_.directory / (".trash-" + id);
    std::error_code ec;
    fs::rename(job.dir, trash, ec);
    trash_.push_back(ec ? job.dir : trash);
    bytesUsed_ -= std::min(bytesUsed_, job.status.bytes);
    jobs_.erase(it);
    wake_.notify_all();
}

void JobManager::emptyTrash() {
    std::vector<fs::path> folders;
    {
        std::lock_guard lock(mutex_);
        folders.swap(trash_);
    }
    for (const fs::path& f : folders) {
        std::error_code ec;
        fs::remove_all(f, ec);
        if (ec && config_.log) config_.log("jobs: cannot delete " + f.string() + ": " + ec.message());
    }
}

} // namespace glyphcast::service