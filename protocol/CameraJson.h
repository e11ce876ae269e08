#pragma once

#include "protocol/Camera.h"

#include <string>
#include <string_view>
#include <variant>

namespace glyphcast::protocol {

// A camera parsed from untrusted text, or the reason it was rejected.
struct CameraParseError {
    std::string message;
};
using CameraParseResult = std::variant<Camera, CameraParseError>;

// Parses {"eye":[x,y,z], "target":[x,y,z], "up":[x,y,z], "fov":degrees}. "up" defaults to
// +y and "fov" to 30; unknown fields, wrong types and invalid cameras (validateCamera) are
// errors. Never throws.
CameraParseResult parseCameraJson(std::string_view text);

std::string cameraToJson(const Camera& camera);

} // namespace glyphcast::protocol