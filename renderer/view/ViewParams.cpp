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

void setClip(ViewParams& v, const protocol::ClipPlanes& planes, const protocol::Camera& camera) {
    v.clipCount = planes.count;
    v.clipCap = planes.cap;
    const glm::dmat3 rotation = protocol::viewRotation(camera);
    for (int k = 0; k < protocol::kMaxClipPlanes; ++k) {
        if (k >= planes.count) {
            v.clipScene[k] = v.clipView[k] = glm::vec4(0.0f);
            continue;
        }
        const protocol::ClipPlane& p = planes.planes[k];
        v.clipScene[k] = glm::vec4(glm::vec3(p.normal), static_cast<float>(p.offset));
        // x = R^T v + eye: dot(n, x) <= d  <=>  dot(R n, v) <= d - dot(n, eye).
        v.clipView[k] = glm::vec4(glm::vec3(rotation * p.normal), static_cast<float>(p.offset - glm::dot(p.normal, camera.eye)));
    }
}

} // namespace glyphcast::view