#include "protocol/Clip.h"
#include "protocol/JsonValues.h"

#include <boost/json.hpp>
#include <glm/geometric.hpp>

#include <cmath>

namespace glyphcast::protocol {

namespace json = boost::json;

ClipPlanes clipPlanes(const Clip& clip) {
    ClipPlanes p;
    p.cap = clip.cap;
    if (clip.slab) {
        glm::dvec3 n(0.0);
        n[clip.slab->axis] = 1.0;
        p.planes[p.count++] = {n, clip.slab->hi};
        p.planes[p.count++] = {-n, -clip.slab->lo};
    }
    if (clip.plane) p.planes[p.count++] = *clip.plane;
    return p;
}

ClipPlanes shifted(const ClipPlanes& planes, const glm::dvec3& origin) {
    ClipPlanes s = planes;
    for (int k = 0; k < s.count; ++k) s.planes[k].offset -= glm::dot(s.planes[k].normal, origin);
    return s;
}

bool outside(const ClipPlanes& planes, const Box3& box) {
    if (box.empty()) return true;
    for (int k = 0; k < planes.count; ++k) {
        const ClipPlane& p = planes.planes[k];
        // The box's corner least far along the normal.
        const glm::dvec3 nearest(p.normal.x >= 0 ? box.lo.x : box.hi.x, p.normal.y >= 0 ? box.lo.y : box.hi.y, p.normal.z >= 0 ? box.lo.z : box.hi.z);
        if (glm::dot(p.normal, nearest) > p.offset) return true;
    }
    return false;
}

namespace {

bool finiteNumber(const json::value& v, double& out) {
    if (!v.is_number()) return false;
    out = v.to_number<double>();
    return std::isfinite(out);
}

std::optional<std::string> readSlab(const json::value& v, Clip& clip) {
    if (v.is_null()) return std::nullopt;
    const json::object* o = v.if_object();
    if (!o) return "\"clip.slab\" must be an object {\"axis\": \"x\"|\"y\"|\"z\", \"range\": [lo, hi]} or null";
    ClipSlab s;
    bool haveAxis = false, haveRange = false;
    for (const auto& [key, value] : *o) {
        if (key == "axis") {
            const json::string* a = value.if_string();
            if (!a || a->size() != 1 || (*a)[0] < 'x' || (*a)[0] > 'z') return "\"clip.slab.axis\" must be \"x\", \"y\" or \"z\"";
            s.axis = (*a)[0] - 'x';
            haveAxis = true;
        } else if (key == "range") {
            const json::array* a = value.if_array();
            if (!a || a->size() != 2 || !finiteNumber((*a)[0], s.lo) || !finiteNumber((*a)[1], s.hi) || s.lo > s.hi)
                return "\"clip.slab.range\" must be [lo, hi] of finite numbers with lo <= hi";
            haveRange = true;
        } else return "unknown field \"" + std::string(key) + "\" in \"clip.slab\"";
    }
    if (!haveAxis || !haveRange) return "\"clip.slab\" needs \"axis\" and \"range\"";
    clip.slab = s;
    return std::nullopt;
}

std::optional<std::string> readPlane(const json::value& v, Clip& clip) {
    if (v.is_null()) return std::nullopt;
    const json::object* o = v.if_object();
    if (!o) return "\"clip.plane\" must be an object {\"normal\": [x, y, z], \"offset\": d} or null";
    ClipPlane p;
    bool haveNormal = false, haveOffset = false;
    for (const auto& [key, value] : *o) {
        if (key == "normal") {
            const double length = readVec3(value, p.normal) ? glm::length(p.normal) : 0.0;
            if (!(length > 1e-12) || !std::isfinite(length)) return "\"clip.plane.normal\" must be 3 finite numbers, not all 0";
            p.normal /= length;
            haveNormal = true;
        } else if (key == "offset") {
            if (!finiteNumber(value, p.offset)) return "\"clip.plane.offset\" must be a finite number";
            haveOffset = true;
        } else return "unknown field \"" + std::string(key) + "\" in \"clip.plane\"";
    }
    if (!haveNormal || !haveOffset) return "\"clip.plane\" needs \"normal\" and \"offset\"";
    clip.plane = p;
    return std::nullopt;
}

} // namespace

ClipParseResult readClip(const json::value& v) {
    Clip clip;
    if (v.is_null()) return clip;
    const json::object* o = v.if_object();
    if (!o) return std::string("\"clip\" must be an object {\"slab\", \"plane\", \"cap\"} or null");
    for (const auto& [key, value] : *o) {
        if (key == "slab") {
            if (auto e = readSlab(value, clip)) return *e;
        } else if (key == "plane") {
            if (auto e = readPlane(value, clip)) return *e;
        } else if (key == "cap") {
            if (!value.is_bool()) return std::string("\"clip.cap\" must be true or false");
            clip.cap = value.get_bool();
        } else return "unknown field \"" + std::string(key) + "\" in \"clip\"";
    }
    return clip;
}

std::string clipToJson(const Clip& clip) {
    if (!clip.active()) return "null";
    json::object o{{"cap", clip.cap}};
    if (clip.slab) o["slab"] = json::object{{"axis", std::string(1, static_cast<char>('x' + clip.slab->axis))}, {"range", json::array{clip.slab->lo, clip.slab->hi}}};
    if (clip.plane)
        o["plane"] = json::object{{"normal", json::array{clip.plane->normal.x, clip.plane->normal.y, clip.plane->normal.z}}, {"offset", clip.plane->offset}};
    return json::serialize(o);
}

} // namespace glyphcast::protocol
