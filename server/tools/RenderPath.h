#pragma once

// glyphcast-render --path: every camera of a camera path into its own image file.

#include "protocol/CameraPath.h"
#include "renderer/data/ParticleSource.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/Scene.h"
#include "server/encode/ImageFile.h"

#include <optional>
#include <string>

namespace glyphcast::tools {

// `pattern` with its one %d / %0Nd replaced by k; nullopt when it has none, more, or another %.
std::optional<std::string> framePattern(const std::string& pattern, std::size_t k);

struct PathRender {
    std::string pathFile;     // for messages
    std::size_t frames = 0;   // exactly this many, or 0: `fps` frames a second of path time
    double fps = 24.0;
    int width = 1024, height = 1024;
    gl::FrameSettings settings;
    std::string outPattern;   // with one frame number pattern (framePattern)
    encode::ImageWriteOptions writeOptions;
    std::string statsJson;    // every frame's FrameStats as a JSON array, when not empty
    data::GridSpec grid;            // for timesteps other than the loaded one
    data::PositionStorage positions = data::PositionStorage::Float;
};

// Renders `path` over `scene` (timestep `loadedStep` of `source`; the path's other timesteps
// are loaded from it with `options` as it reaches them). The renderer keeps its occluders from
// frame to frame, as the server's jobs do. Prints a line a frame and a summary; returns the
// process's exit status.
int renderPath(const PathRender& job, const protocol::CameraPath& path, data::ParticleSource& source, const data::LoadOptions& options, std::size_t loadedStep, gl::Scene& scene,
               gl::FrameRenderer& renderer, const protocol::Box3& bounds);

} // namespace glyphcast::tools