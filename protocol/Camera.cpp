#include "protocol/Camera.h"

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

namespace glyphcast::protocol {
namespace {

bool finite(const glm::dvec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// Rotation of v about the unit axis by angle (Rodrigues).
glm::dvec3 rotate(const glm::dvec3& v, const glm::dvec3& axis, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    return v * c + glm::cross(axis, v) * s + axis * glm::dot(axis, v) * (1.0 - c);
}

} // namespace

std::optional<std::string> validateCamera(const Camera& camera) {
    if (!finite(camera.eye)) return "camera eye is not finite";
    if (!finite(camera.target)) return "camera target is not finite";
    if (!finite(camera.up)) return "camera up is not finite";
    auto inRange = [](const glm::dvec3& v) { return std::abs(v.x) <= kMaxCameraCoordinate && std::abs(v.y) <= kMaxCameraCoordinate && std::abs(v.z) <= kMaxCameraCoordinate; };
    if (!inRange(camera.eye)) return "camera eye is out of range (coordinates up to 1e30)";
    if (!inRange(camera.target)) return "camera target is out of range (coordinates up to 1e30)";
    if (!inRange(camera.up)) return "camera up is out of range (coordinates up to 1e30)";
    if (!std::isfinite(camera.fovYDegrees) || camera.fovYDegrees <= 0.0 || camera.fovYDegrees >= 180.0)
        return "camera fov must be inside (0, 180) degrees";
    const glm::dvec3 view = camera.target - camera.eye;
    const double viewLength = glm::length(view);
    // Relative test: an eye 1e7 from the origin may sit 1 unit from its target.
    const double scale = std::max({glm::length(camera.eye), glm::length(camera.target), 1e-300});
    if (!(viewLength > scale * 1e-12)) return "camera eye and target coincide";
    const double upLength = glm::length(camera.up);
    if (!(upLength > 0.0)) return "camera up vector has zero length";
    if (!(upLength >= kMinCameraUpLength)) return "camera up vector is too short (length under 1e-30)";
    const double sine = glm::length(glm::cross(view / viewLength, camera.up / upLength));
    if (!(sine > 1e-9)) return "camera up vector is parallel to the view direction";
    return std::nullopt;
}

CameraFrame cameraFrame(const Camera& camera) {
    CameraFrame f;
    f.forward = glm::normalize(camera.target - camera.eye);
    f.right = glm::normalize(glm::cross(f.forward, camera.up));
    f.up = glm::cross(f.right, f.forward);
    return f;
}

glm::dmat3 viewRotation(const Camera& camera) {
    const CameraFrame f = cameraFrame(camera);
    // glm is column-major: m[col][row]. Rows are right, up, -forward.
    glm::dmat3 m;
    for (int i = 0; i < 3; ++i) {
        m[i][0] = f.right[i];
        m[i][1] = f.up[i];
        m[i][2] = -f.forward[i];
    }
    return m;
}

ClipRange fitClipRange(const Camera& camera, const Box3& bounds) {
    const CameraFrame f = cameraFrame(camera);
    if (bounds.empty()) return {1e-3, 1.0};
    double nearest = std::numeric_limits<double>::infinity();
    double farthest = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < 8; ++i) {
        const double depth = glm::dot(bounds.corner(i) - camera.eye, f.forward);
        nearest = std::min(nearest, depth);
        farthest = std::max(farthest, depth);
    }
    // Margins are relative so they stay meaningful at every scale.
    const double extent = std::max(bounds.diagonal(), 1e-30);
    ClipRange range;
    range.farPlane = std::max(farthest + 1e-3 * extent, extent * 1e-6);
    range.nearPlane = std::max(nearest - 1e-3 * extent, range.farPlane * kMinNearFarRatio);
    if (!(range.nearPlane < range.farPlane)) range.nearPlane = range.farPlane * kMinNearFarRatio;
    return range;
}

std::optional<ViewName> parseViewName(std::string_view name) {
    if (name == "front") return ViewName::Front;
    if (name == "back") return ViewName::Back;
    if (name == "top") return ViewName::Top;
    if (name == "side") return ViewName::Side;
    if (name == "iso") return ViewName::Iso;
    return std::nullopt;
}

std::string_view viewNameString(ViewName view) {
    switch (view) {
    case ViewName::Front: return "front";
    case ViewName::Back: return "back";
    case ViewName::Top: return "top";
    case ViewName::Side: return "side";
    case ViewName::Iso: return "iso";
    }
    return "front";
}

Camera namedView(ViewName view, const Box3& bounds, double aspect, double fovYDegrees) {
    glm::dvec3 direction{0.0, 0.0, 1.0};  // from the target towards the eye
    glm::dvec3 up{0.0, 1.0, 0.0};
    switch (view) {
    case ViewName::Front: break;
    case ViewName::Back: direction = {0.0, 0.0, -1.0}; break;
    case ViewName::Top: direction = {0.0, 1.0, 0.0}; up = {0.0, 0.0, -1.0}; break;
    case ViewName::Side: direction = {1.0, 0.0, 0.0}; break;
    case ViewName::Iso: direction = glm::normalize(glm::dvec3(1.0, 1.0, 1.0)); break;
    }
    Camera camera;
    camera.fovYDegrees = fovYDegrees;
    camera.up = up;
    const Box3 box = bounds.empty() ? Box3{glm::dvec3(-1.0), glm::dvec3(1.0)} : bounds;
    camera.target = box.centre();
    camera.eye = camera.target + direction;
    const CameraFrame f = cameraFrame(camera);

    // Each corner, at offset (x, y, z) in the camera frame (z towards the eye), is inside the
    // frustum when |x| <= (d - z) tan(fovX/2) and |y| <= (d - z) tan(fovY/2).
    const double tanY = std::tan(glm::radians(fovYDegrees) * 0.5);
    const double tanX = tanY * std::max(aspect, 1e-6);
    const double margin = 1.05;
    double distance = 0.0;
    for (int i = 0; i < 8; ++i) {
        const glm::dvec3 offset = box.corner(i) - camera.target;
        const double x = std::abs(glm::dot(offset, f.right)) * margin;
        const double y = std::abs(glm::dot(offset, f.up)) * margin;
        const double z = glm::dot(offset, -f.forward);
        distance = std::max({distance, z + x / tanX, z + y / tanY});
    }
    distance = std::max(distance, box.diagonal() * 1e-3 + 1e-30);
    camera.eye = camera.target + direction * distance;
    return camera;
}

Camera orbit(const Camera& camera, double yawRadians, double pitchRadians) {
    const CameraFrame f = cameraFrame(camera);
    glm::dvec3 offset = camera.eye - camera.target;
    glm::dvec3 up = f.up;
    offset = rotate(offset, f.up, yawRadians);
    const glm::dvec3 right = rotate(f.right, f.up, yawRadians);
    offset = rotate(offset, right, pitchRadians);
    up = rotate(up, right, pitchRadians);
    Camera result = camera;
    result.eye = camera.target + offset;
    result.up = up;
    return result;
}

Camera dolly(const Camera& camera, double factor) {
    Camera result = camera;
    result.eye = camera.target + (camera.eye - camera.target) * factor;
    return result;
}

} // namespace glyphcast::protocol