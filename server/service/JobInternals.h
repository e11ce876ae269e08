#pragma once

// JobManager's insides, shared by Jobs.cpp (the queue, the folder, the HTTP side) and
// JobWorker.cpp (the thread that renders the frames). Not for other users.

#include "server/encode/MovieWriter.h"
#include "server/service/Jobs.h"

#include <cstdio>
#include <filesystem>
#include <string>

namespace glyphcast::service {

struct JobManager::Job {
    JobStatus status;
    JobRequest request;
    std::filesystem::path dir;
    std::uint64_t order = 0;  // submission order, for eviction
    std::uint64_t rendererKey = 0;
    bool cancel = false;
    std::unique_ptr<encode::MovieWriter> movie;  // the worker's, while the job runs
};

inline constexpr const char* kMovieName = "movie.mp4";

// Frame k's file name in a job's folder: 00007.png.
inline std::string frameName(std::size_t k, protocol::ImageFormat format) {
    char name[32];
    std::snprintf(name, sizeof name, "%05zu.%s", k, std::string(protocol::imageExtension(format)).c_str());
    return name;
}

} // namespace glyphcast::service