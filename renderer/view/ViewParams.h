#pragma once

#include "protocol/Camera.h"
#include "protocol/Clip.h"

#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <array>

namespace glyphcast::view {

// Everything the glyph shaders need to know about the view, in the precision they use it.
// Pure math, no GL: tests and the CPU reference use it too.
struct ViewParams {
    glm::vec3 eyeHigh{0.0f};   // float(eye)
    glm::vec3 eyeLow{0.0f};    // float(eye - double(eyeHigh)): the rounding error of eyeHigh
    glm::mat3 viewRotation{1.0f};
    glm::vec2 projScale{1.0f};  // (1 / (aspect tan(fov/2)), 1 / tan(fov/2))
    glm::ivec2 viewport{1, 1};
    float nearPlane = 1e-3f;    // no far plane: the depth buffer is reversed and infinite
    // The clip's half-spaces (dot(n, x) <= d kept; xyz = n, w = d), in the scene's frame for the
    // tests by centre and in view space (the eye at the origin) for the ray cast's caps.
    int clipCount = 0;
    bool clipCap = false;
    std::array<glm::vec4, protocol::kMaxClipPlanes> clipScene{};
    std::array<glm::vec4, protocol::kMaxClipPlanes> clipView{};

    bool operator==(const ViewParams&) const = default;
};

// Precondition: validateCamera(camera) is nullopt, width and height > 0.
ViewParams makeViewParams(const protocol::Camera& camera, const protocol::ClipRange& clip, int width, int height);
// Sets v's clip from planes in the scene's frame, for `camera` in that frame too.
void setClip(ViewParams& v, const protocol::ClipPlanes& scenePlanes, const protocol::Camera& camera);

} // namespace glyphcast::view