#include "protocol/CameraJson.h"

#include <boost/json.hpp>

#include <cstdio>

namespace glyphcast {
namespace {

namespace json = boost::json;

// Reads a 3-vector of numbers; false with `error` set when it is anything else.
bool readVec3(const json::value& v, const char* name, glm::dvec3& out, std::string& error) {
    const json::array* a = v.if_array();
    if (!a || a->size() != 3) {
        error = std::string("camera field \"") + name + "\" must be an array of 3 numbers";
        return false;
    }
    for (std::size_t i = 0; i < 3; ++i) {
        const json::value& e = (*a)[i];
        if (!e.is_number()) {
            error = std::string("camera field \"") + name + "\" must be an array of 3 numbers";
            return false;
        }
        out[static_cast<int>(i)] = e.to_number<double>();
    }
    return true;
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

    Camera camera;
    bool haveEye = false, haveTarget = false;
    std::string error;
    for (const auto& [key, value] : *obj) {
        if (key == "eye") {
            if (!readVec3(value, "eye", camera.eye, error)) return CameraParseError{error};
            haveEye = true;
        } else if (key == "target") {
            if (!readVec3(value, "target", camera.target, error)) return CameraParseError{error};
            haveTarget = true;
        } else if (key == "up") {
            if (!readVec3(value, "up", camera.up, error)) return CameraParseError{error};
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

} // namespace glyphcast
