#include "renderer/view/ViewParams.h"

#include <glm/trigonometric.hpp>

#include <cmath>

namespace glyphcast::view {

ViewParams makeViewParams(const protocol::Camera& camera, const protocol::ClipRange& clip, int width, int height) {
    ViewParams v;
    v.eyeHigh = glm::vec3(camera.eye);
    v.eyeLow = glm::vec3(camera.eye - glm::dvec3(v.eyeHigh));
    v.viewRotation = glm::mat3(protocol::viewRotation(camera));
    const double tanHalf = std::tan(glm::radians(camera.fovYDegrees) * 0.5);
    const double aspect = static_cast<double>(width) / static_cast<double>(height);
    v.projScale = glm::vec2(static_cast<float>(1.0 / (aspect * tanHalf)), static_cast<float>(1.0 / tanHalf));
    v.viewport = {width, height};
    v.nearPlane = static_cast<float>(clip.nearPlane);
    return v;
}

} // namespace glyphcast::view