#pragma once

#include "protocol/Camera.h"

#include <initializer_list>
#include <string>
#include <string_view>
#include <variant>

namespace boost::json {
class object;
}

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
// The same from an object already parsed (a camera message, an API request's "camera"), so a
// camera is read once where it comes in; `others` names the enclosing message's own fields,
// which are skipped.
CameraParseResult readCamera(const boost::json::object& fields, std::initializer_list<std::string_view> others = {});

std::string cameraToJson(const Camera& camera);

} // namespace glyphcast::protocol