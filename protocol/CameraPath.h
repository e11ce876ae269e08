#pragma once

#include "protocol/Box3.h"
#include "protocol/Camera.h"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace boost::json {
class value;
}

namespace glyphcast::protocol {

// A scripted camera path (docs/PROTOCOL.md, "Camera paths"): keyframes interpolated smoothly,
// or one of the generators (orbit, fly-through, zoom). Parsed from untrusted JSON; generators
// may leave their eye and target out, and then frame the data set they are rendered against.

struct PathKeyframe {
    double time = 0.0;  // seconds, strictly increasing along the path
    Camera camera;
    std::optional<double> timestep;  // keyed data timestep; linear between keys, rounded
};

struct OrbitPath {
    std::optional<glm::dvec3> target;  // default: the centre of the data
    std::optional<glm::dvec3> eye;     // default: in front (+z), framing the data's bounding sphere
    glm::dvec3 axis{0.0, 1.0, 0.0};    // rotation axis through the target, right-handed
    double degrees = 360.0;
    double duration = 10.0;
    double fov = 30.0;
};

struct FlyPath {  // the eye moves from `from` to `to` at constant speed
    glm::dvec3 from{0.0};
    glm::dvec3 to{0.0};
    std::optional<glm::dvec3> target;  // looked at throughout; default: straight ahead
    glm::dvec3 up{0.0, 1.0, 0.0};
    double duration = 10.0;
    double fov = 30.0;
};

struct ZoomPath {  // the eye moves towards the target, its distance scaled by `factor` overall
    std::optional<glm::dvec3> target;
    std::optional<glm::dvec3> eye;
    glm::dvec3 up{0.0, 1.0, 0.0};
    double factor = 0.25;  // geometric, so the apparent speed is constant
    double duration = 5.0;
    double fov = 30.0;
};

enum class PathInterpolation { CatmullRom, Linear };

struct CameraPath {
    std::variant<std::vector<PathKeyframe>, OrbitPath, FlyPath, ZoomPath> shape;
    PathInterpolation interpolation = PathInterpolation::CatmullRom;  // keyframes only
    std::optional<std::pair<double, double>> timesteps;  // generators: first and last timestep

    double duration() const;   // the time of the end: a keyframed path's last key
    double startTime() const;  // its first key (0 for the generators)
    // Whether the last instant shows what the first does (an orbit by whole turns): frames
    // then stop one step short of the end so that the movie loops.
    bool closed() const;
};

struct CameraSample {
    double time = 0.0;
    Camera camera;
    std::uint64_t timestep = 0;
};

inline constexpr std::size_t kMaxPathKeyframes = 10000;
inline constexpr std::size_t kMaxPathFrames = 100000;

// Parses a path; the error names the field. Never throws.
std::variant<CameraPath, std::string> parseCameraPath(std::string_view json);
// The same from a value already parsed (an API request's "path").
std::variant<CameraPath, std::string> readCameraPath(const boost::json::value& path);

// `frames` cameras evenly spaced in time: t_k = duration * k / (frames - 1), both ends included,
// or duration * k / frames for a closed path. `bounds` (spheres' box) and `aspect` place the
// generators' defaults. The up vector is kept continuous: each frame turns the previous one's
// up about the view axis towards the keyed up (keyframes' ups blended, made orthogonal to the
// view), all the way where that is well defined and less where it fades (the view nearly along
// it, or opposite keyed ups cancelling), so the image rolls instead of flipping. An error when a
// sample is not a valid camera (a path through its target).
std::variant<std::vector<CameraSample>, std::string> samplePath(const CameraPath& path, std::size_t frames, const Box3& bounds, double aspect);

// Frames for `fps` over the path's duration (at least 1).
std::size_t pathFrameCount(const CameraPath& path, double fps);

} // namespace glyphcast::protocol