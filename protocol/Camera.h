#pragma once

#include "protocol/Box3.h"

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include <optional>
#include <string>
#include <string_view>

namespace glyphcast::protocol {

// A pinhole camera in world space (right-handed: the view looks along -z of its own frame,
// y up). Positions are double so a camera far from the origin keeps sub-radius precision;
// the renderer subtracts the eye before anything goes to float.
struct Camera {
    glm::dvec3 eye{0.0, 0.0, 1.0};
    glm::dvec3 target{0.0};
    glm::dvec3 up{0.0, 1.0, 0.0};
    double fovYDegrees = 30.0;  // full vertical field of view, in (0, 180)
};

// Distances along the view direction from the eye to the near and far planes (world units).
struct ClipRange {
    double nearPlane = 0.0;
    double farPlane = 0.0;
};

// Orthonormal camera frame: right, true up, and forward (unit, eye towards target).
struct CameraFrame {
    glm::dvec3 right;
    glm::dvec3 up;
    glm::dvec3 forward;
};

// Coordinates a camera may hold: the renderer takes them to float (relative to the data), and a
// double past float's range converts with undefined behaviour; 1e30 leaves room for the data's
// own offset and for squaring lengths.
inline constexpr double kMaxCameraCoordinate = 1e30;
// The shortest up vector taken: below it (float's normal range and far beyond any real one)
// its direction is noise.
inline constexpr double kMinCameraUpLength = 1e-30;

// nullopt when the camera can be rendered; otherwise why not (NaN or Inf, a coordinate past
// kMaxCameraCoordinate, eye == target, an up vector shorter than kMinCameraUpLength or parallel
// to the view, fov outside (0, 180)).
std::optional<std::string> validateCamera(const Camera& camera);

// Precondition: validateCamera(camera) is nullopt.
CameraFrame cameraFrame(const Camera& camera);

// World-to-view rotation: rows are right, up and -forward, so view space looks along -z.
glm::dmat3 viewRotation(const Camera& camera);

// Near and far planes that enclose `bounds` (which should already include particle radii)
// as tightly as possible. When the camera is inside the box, near becomes a small fraction of
// far: with a reversed floating-point depth buffer that costs no visible precision.
ClipRange fitClipRange(const Camera& camera, const Box3& bounds);

// The smallest ratio of near to far that fitClipRange will produce.
inline constexpr double kMinNearFarRatio = 1e-7;

enum class ViewName { Front, Back, Top, Side, Iso };
std::optional<ViewName> parseViewName(std::string_view name);
std::string_view viewNameString(ViewName view);

// A camera looking at the centre of `bounds` from the named direction, far enough away that
// the whole box fits into a viewport of the given aspect (width / height) with a small margin.
//   front: from +z, up +y   back: from -z, up +y   top: from +y, up -z
//   side: from +x, up +y    iso: from (+1, +1, +1), up +y
Camera namedView(ViewName view, const Box3& bounds, double aspect, double fovYDegrees = 30.0);

// Rotates the eye around the target: yaw about the camera's up vector, pitch about its right
// vector (radians). The distance to the target is kept; the up vector follows the pitch, so
// passing over a pole never flips the image.
Camera orbit(const Camera& camera, double yawRadians, double pitchRadians);

// Moves the eye towards (factor < 1) or away from (factor > 1) the target.
Camera dolly(const Camera& camera, double factor);

} // namespace glyphcast::protocol