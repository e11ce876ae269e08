#include "protocol/CameraJson.h"
#include "protocol/JsonValues.h"

#include <boost/json.hpp>

#include <algorithm>
#include <cstdio>

namespace glyphcast::protocol {
namespace {

namespace json = boost::json;

// A camera field that must be a 3-vector of numbers.
bool readCameraField(const json::value& v, const char* name, glm::dvec3& out, std::string& error) {
    if (protocol::readVec3(v, out)) return true;
    error = std::string("camera field \"") + name + "\" must be an array of 3 numbers";
    return false;
}

} // namespace

CameraParseResult parseCameraJson(std::string_view text) {
    boost::system::error_code ec;
    json::parse_options options;
    options.max_depth = 8;
    const json::value root = json::parse(json::string_view(text.data(), text.size()), ec, {}, options);
    if (ec) return CameraParseError{"camera is not valid JSON: " + ec.message()};
    const json::object* obj = root.if_object();
    if (!obj) return CameraParseError{"camera must be a JSON object"};
    return readCamera(*obj);
}

CameraParseResult readCamera(const json::object& fields, std::initializer_list<std::string_view> others) {
    Camera camera;
    bool haveEye = false, haveTarget = false;
    std::string error;
    for (const auto& [key, value] : fields) {
        if (std::find(others.begin(), others.end(), std::string_view(key)) != others.end()) continue;
        if (key == "eye") {
            if (!readCameraField(value, "eye", camera.eye, error)) return CameraParseError{error};
            haveEye = true;
        } else if (key == "target") {
            if (!readCameraField(value, "target", camera.target, error)) return CameraParseError{error};
            haveTarget = true;
        } else if (key == "up") {
            if (!readCameraField(value, "up", camera.up, error)) return CameraParseError{error};
        } else if (key == "fov") {
            if (!value.is_number()) return CameraParseError{"camera field \"fov\" must be a number"};
            camera.fovYDegrees = value.to_number<double>();
        } else {
            return CameraParseError{"unknown camera field \"" + std::string(key) + "\""};
        }
    }
    if (!haveEye) return CameraParseError{"camera needs \"eye\""};
    if (!haveTarget) return CameraParseError{"camera needs \"target\""};
    if (auto invalid = validateCamera(camera)) return CameraParseError{*invalid};
    return camera;
}

std::string cameraToJson(const Camera& c) {
    char buffer[512];
    std::snprintf(buffer, sizeof buffer,
                  "{\"eye\":[%.17g,%.17g,%.17g],\"target\":[%.17g,%.17g,%.17g],"
                  "\"up\":[%.17g,%.17g,%.17g],\"fov\":%.17g}",
                  c.eye.x, c.eye.y, c.eye.z, c.target.x, c.target.y, c.target.z, c.up.x, c.up.y,
                  c.up.z, c.fovYDegrees);
    return buffer;
}

} // namespace glyphcast::protocol