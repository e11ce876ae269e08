#include "protocol/CameraPath.h"
#include "protocol/JsonValues.h"

#include <boost/json.hpp>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace glyphcast::protocol {
namespace {

namespace json = boost::json;
using FieldError = std::optional<std::string>;  // what is wrong with a field, or nothing

std::string quoted(std::string_view where, std::string_view name) {
    return where.empty() ? "\"" + std::string(name) + "\"" : std::string(where) + " \"" + std::string(name) + "\"";
}

FieldError readNumber(const json::value& v, std::string_view where, std::string_view name, double lo, double hi, double& out) {
    if (!v.is_number()) return quoted(where, name) + " must be a number";
    out = v.to_number<double>();
    if (!std::isfinite(out) || out < lo || out > hi) {
        char range[96];
        std::snprintf(range, sizeof range, " must be a finite number in [%g, %g]", lo, hi);
        return quoted(where, name) + range;
    }
    return std::nullopt;
}

FieldError readPathVec3(const json::value& v, std::string_view where, std::string_view name, glm::dvec3& out) {
    const json::array* a = v.if_array();
    if (!a || a->size() != 3) return quoted(where, name) + " must be an array of 3 numbers";
    if (!protocol::readVec3(v, out) || !std::isfinite(out.x) || !std::isfinite(out.y) || !std::isfinite(out.z))
        return quoted(where, name) + " must be an array of 3 finite numbers";
    return std::nullopt;
}

FieldError readOptionalVec3(const json::value& v, std::string_view where, std::string_view name, std::optional<glm::dvec3>& out) {
    glm::dvec3 value{0.0};
    if (auto e = readPathVec3(v, where, name, value)) return e;
    out = value;
    return std::nullopt;
}

constexpr double kMaxDuration = 86400.0;
constexpr double kMaxTimestep = 9007199254740992.0;

FieldError parseKeyframes(const json::value& v, std::vector<PathKeyframe>& out) {
    const json::array* a = v.if_array();
    if (!a || a->empty()) return std::string("\"keyframes\" must be a non-empty array");
    if (a->size() > kMaxPathKeyframes) return "\"keyframes\" holds more than " + std::to_string(kMaxPathKeyframes) + " keyframes";
    for (std::size_t k = 0; k < a->size(); ++k) {
        const std::string where = "keyframe " + std::to_string(k);
        const json::object* o = (*a)[k].if_object();
        if (!o) return where + " must be an object";
        PathKeyframe key;
        bool haveTime = false, haveEye = false, haveTarget = false;
        for (const auto& [name, value] : *o) {
            FieldError e;
            if (name == "time") {
                e = readNumber(value, where, "time", 0.0, kMaxDuration, key.time);
                haveTime = true;
            } else if (name == "eye") {
                e = readPathVec3(value, where, "eye", key.camera.eye);
                haveEye = true;
            } else if (name == "target") {
                e = readPathVec3(value, where, "target", key.camera.target);
                haveTarget = true;
            } else if (name == "up") e = readPathVec3(value, where, "up", key.camera.up);
            else if (name == "fov") e = readNumber(value, where, "fov", 1e-3, 179.0, key.camera.fovYDegrees);
            else if (name == "timestep") {
                double t = 0;
                e = readNumber(value, where, "timestep", 0.0, kMaxTimestep, t);
                key.timestep = t;
            } else e = where + " has an unknown field \"" + std::string(name) + "\"";
            if (e) return e;
        }
        if (!haveTime) return where + " needs \"time\"";
        if (!haveEye) return where + " needs \"eye\"";
        if (!haveTarget) return where + " needs \"target\"";
        if (auto invalid = validateCamera(key.camera)) return where + ": " + *invalid;
        if (k > 0 && !(key.time > out.back().time)) return where + ": \"time\" must be later than the keyframe before";
        out.push_back(key);
    }
    return std::nullopt;
}

FieldError parseOrbit(const json::value& v, OrbitPath& p) {
    const json::object* o = v.if_object();
    if (!o) return std::string("\"orbit\" must be an object");
    for (const auto& [name, value] : *o) {
        FieldError e;
        if (name == "target") e = readOptionalVec3(value, "orbit", "target", p.target);
        else if (name == "eye") e = readOptionalVec3(value, "orbit", "eye", p.eye);
        else if (name == "axis") e = readPathVec3(value, "orbit", "axis", p.axis);
        else if (name == "degrees") e = readNumber(value, "orbit", "degrees", -36000.0, 36000.0, p.degrees);
        else if (name == "duration") e = readNumber(value, "orbit", "duration", 0.0, kMaxDuration, p.duration);
        else if (name == "fov") e = readNumber(value, "orbit", "fov", 1e-3, 179.0, p.fov);
        else e = "orbit has an unknown field \"" + std::string(name) + "\"";
        if (e) return e;
    }
    if (!(glm::length(p.axis) > 0.0)) return std::string("orbit \"axis\" has zero length");
    return std::nullopt;
}

FieldError parseFly(const json::value& v, FlyPath& p) {
    const json::object* o = v.if_object();
    if (!o) return std::string("\"fly\" must be an object");
    bool haveFrom = false, haveTo = false;
    for (const auto& [name, value] : *o) {
        FieldError e;
        if (name == "from") {
            e = readPathVec3(value, "fly", "from", p.from);
            haveFrom = true;
        } else if (name == "to") {
            e = readPathVec3(value, "fly", "to", p.to);
            haveTo = true;
        } else if (name == "target") e = readOptionalVec3(value, "fly", "target", p.target);
        else if (name == "up") e = readPathVec3(value, "fly", "up", p.up);
        else if (name == "duration") e = readNumber(value, "fly", "duration", 0.0, kMaxDuration, p.duration);
        else if (name == "fov") e = readNumber(value, "fly", "fov", 1e-3, 179.0, p.fov);
        else e = "fly has an unknown field \"" + std::string(name) + "\"";
        if (e) return e;
    }
    if (!haveFrom || !haveTo) return std::string("fly needs \"from\" and \"to\"");
    if (!p.target && p.from == p.to) return std::string("fly \"from\" and \"to\" coincide, and there is no \"target\" to look at");
    return std::nullopt;
}

FieldError parseZoom(const json::value& v, ZoomPath& p) {
    const json::object* o = v.if_object();
    if (!o) return std::string("\"zoom\" must be an object");
    for (const auto& [name, value] : *o) {
        FieldError e;
        if (name == "target") e = readOptionalVec3(value, "zoom", "target", p.target);
        else if (name == "eye") e = readOptionalVec3(value, "zoom", "eye", p.eye);
        else if (name == "up") e = readPathVec3(value, "zoom", "up", p.up);
        else if (name == "factor") e = readNumber(value, "zoom", "factor", 1e-6, 1e6, p.factor);
        else if (name == "duration") e = readNumber(value, "zoom", "duration", 0.0, kMaxDuration, p.duration);
        else if (name == "fov") e = readNumber(value, "zoom", "fov", 1e-3, 179.0, p.fov);
        else e = "zoom has an unknown field \"" + std::string(name) + "\"";
        if (e) return e;
    }
    return std::nullopt;
}

glm::dvec3 rotate(const glm::dvec3& v, const glm::dvec3& axis, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    return v * c + glm::cross(axis, v) * s + axis * glm::dot(axis, v) * (1.0 - c);
}

// Non-uniform Catmull-Rom through p1 (at t1) and p2 (at t2), with neighbours p0 and p3
// (Barry and Goldman's pyramid, knots at the keyframe times): C1 in time, endpoints exact.
glm::dvec3 catmullRom(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, const glm::dvec3& p3, double t0, double t1, double t2,
                      double t3, double t) {
    auto lerp = [t](const glm::dvec3& a, const glm::dvec3& b, double ta, double tb) { return (a * (tb - t) + b * (t - ta)) / (tb - ta); };
    const glm::dvec3 a1 = lerp(p0, p1, t0, t1), a2 = lerp(p1, p2, t1, t2), a3 = lerp(p2, p3, t2, t3);
    const glm::dvec3 b1 = lerp(a1, a2, t0, t2), b2 = lerp(a2, a3, t1, t3);
    return lerp(b1, b2, t1, t2);
}

glm::dvec3 unit(const glm::dvec3& v) {
    const double l = glm::length(v);
    return l > 0.0 ? v / l : v;
}

// What a path asks for at time t, before the up vector is made orthogonal. `up` is at most
// unit length: keyframes blend their unit ups linearly (shorter between opposite ones).
struct RawSample {
    glm::dvec3 eye, target, up;
    double fov = 30.0;
    double timestep = 0.0;
};

// A camera framing the bounding sphere of `bounds` from +z (an orbit's default).
glm::dvec3 defaultEye(const glm::dvec3& target, const Box3& bounds, double fovY, double aspect) {
    const Box3 box = bounds.empty() ? Box3{glm::dvec3(-1.0), glm::dvec3(1.0)} : bounds;
    const double radius = std::max(glm::length(box.hi - box.lo) * 0.5, 1e-9) + glm::length(box.centre() - target);
    const double halfY = glm::radians(fovY) * 0.5;
    const double half = std::min(halfY, std::atan(std::tan(halfY) * std::max(aspect, 1e-6)));
    return target + glm::dvec3(0.0, 0.0, radius * 1.05 / std::sin(half));
}

RawSample evaluateKeyframes(const std::vector<PathKeyframe>& keys, PathInterpolation interpolation, double t) {
    RawSample s;
    const std::size_t n = keys.size();
    std::size_t i = 0;
    while (i + 2 < n && t > keys[i + 1].time) ++i;
    if (n == 1 || t <= keys.front().time) {
        s = {keys.front().camera.eye, keys.front().camera.target, keys.front().camera.up, keys.front().camera.fovYDegrees, 0.0};
    } else if (t >= keys.back().time) {
        s = {keys.back().camera.eye, keys.back().camera.target, keys.back().camera.up, keys.back().camera.fovYDegrees, 0.0};
    } else {
        const PathKeyframe& k1 = keys[i];
        const PathKeyframe& k2 = keys[i + 1];
        const double u = (t - k1.time) / (k2.time - k1.time);
        if (interpolation == PathInterpolation::Linear) {
            s.eye = glm::mix(k1.camera.eye, k2.camera.eye, u);
            s.target = glm::mix(k1.camera.target, k2.camera.target, u);
        } else {
            // Phantom neighbours past the ends, reflected, so the end segments stay straight-ish.
            auto point = [&](std::ptrdiff_t k, auto member) -> std::pair<glm::dvec3, double> {
                if (k < 0) return {2.0 * (keys[0].camera.*member) - keys[1].camera.*member, 2.0 * keys[0].time - keys[1].time};
                if (k >= static_cast<std::ptrdiff_t>(n))
                    return {2.0 * (keys[n - 1].camera.*member) - keys[n - 2].camera.*member, 2.0 * keys[n - 1].time - keys[n - 2].time};
                return {keys[static_cast<std::size_t>(k)].camera.*member, keys[static_cast<std::size_t>(k)].time};
            };
            const auto ii = static_cast<std::ptrdiff_t>(i);
            auto spline = [&](auto member) {
                const auto [p0, t0] = point(ii - 1, member);
                const auto [p3, t3] = point(ii + 2, member);
                return catmullRom(p0, k1.camera.*member, k2.camera.*member, p3, t0, k1.time, k2.time, t3, t);
            };
            s.eye = spline(&Camera::eye);
            s.target = spline(&Camera::target);
        }
        s.up = glm::mix(glm::normalize(k1.camera.up), glm::normalize(k2.camera.up), u);
        s.fov = glm::mix(k1.camera.fovYDegrees, k2.camera.fovYDegrees, u);
    }
    // Keyed timesteps: linear between the keys that have one, held before the first and after the last.
    const PathKeyframe* before = nullptr;
    const PathKeyframe* after = nullptr;
    for (const PathKeyframe& k : keys) {
        if (!k.timestep) continue;
        if (k.time <= t) before = &k;
        else if (!after) after = &k;
    }
    if (before && after) s.timestep = glm::mix(*before->timestep, *after->timestep, (t - before->time) / (after->time - before->time));
    else if (before) s.timestep = *before->timestep;
    else if (after) s.timestep = *after->timestep;
    return s;
}

RawSample evaluate(const CameraPath& path, double t, const Box3& bounds, double aspect) {
    const double duration = path.duration();
    const double s = duration > 0.0 ? std::clamp(t / duration, 0.0, 1.0) : 0.0;
    const glm::dvec3 centre = bounds.empty() ? glm::dvec3(0.0) : bounds.centre();
    RawSample r;
    if (const auto* keys = std::get_if<std::vector<PathKeyframe>>(&path.shape)) {
        r = evaluateKeyframes(*keys, path.interpolation, t);
    } else if (const auto* o = std::get_if<OrbitPath>(&path.shape)) {
        r.target = o->target.value_or(centre);
        const glm::dvec3 eye0 = o->eye.value_or(defaultEye(r.target, bounds, o->fov, aspect));
        const glm::dvec3 axis = glm::normalize(o->axis);
        r.eye = r.target + rotate(eye0 - r.target, axis, glm::radians(o->degrees) * s);
        r.up = axis;
        r.fov = o->fov;
    } else if (const auto* f = std::get_if<FlyPath>(&path.shape)) {
        r.eye = glm::mix(f->from, f->to, s);
        r.target = f->target.value_or(r.eye + (f->to - f->from));
        r.up = unit(f->up);
        r.fov = f->fov;
    } else if (const auto* z = std::get_if<ZoomPath>(&path.shape)) {
        r.target = z->target.value_or(centre);
        const glm::dvec3 eye0 = z->eye.value_or(defaultEye(r.target, bounds, z->fov, aspect));
        r.eye = r.target + (eye0 - r.target) * std::pow(z->factor, s);
        r.up = unit(z->up);
        r.fov = z->fov;
    }
    if (path.timesteps) r.timestep = glm::mix(path.timesteps->first, path.timesteps->second, s);
    return r;
}

} // namespace

double CameraPath::duration() const {
    if (const auto* keys = std::get_if<std::vector<PathKeyframe>>(&shape)) return keys->back().time;
    if (const auto* o = std::get_if<OrbitPath>(&shape)) return o->duration;
    if (const auto* f = std::get_if<FlyPath>(&shape)) return f->duration;
    return std::get<ZoomPath>(shape).duration;
}

double CameraPath::startTime() const {
    const auto* keys = std::get_if<std::vector<PathKeyframe>>(&shape);
    return keys ? keys->front().time : 0.0;
}

bool CameraPath::closed() const {
    const auto* o = std::get_if<OrbitPath>(&shape);
    if (!o || o->degrees == 0.0 || std::fmod(std::abs(o->degrees), 360.0) != 0.0) return false;
    return !timesteps || timesteps->first == timesteps->second;
}

std::variant<CameraPath, std::string> parseCameraPath(std::string_view text) {
    boost::system::error_code ec;
    json::parse_options options;
    options.max_depth = 8;
    const json::value root = json::parse(json::string_view(text.data(), text.size()), ec, {}, options);
    if (ec) return "path is not valid JSON: " + ec.message();
    return readCameraPath(root);
}

std::variant<CameraPath, std::string> readCameraPath(const json::value& root) {
    const json::object* o = root.if_object();
    if (!o) return std::string("path must be a JSON object");
    CameraPath path;
    int shapes = 0;
    for (const auto& [name, value] : *o) {
        FieldError e;
        if (name == "keyframes") {
            std::vector<PathKeyframe> keys;
            e = parseKeyframes(value, keys);
            path.shape = std::move(keys);
            ++shapes;
        } else if (name == "orbit") {
            OrbitPath p;
            e = parseOrbit(value, p);
            path.shape = p;
            ++shapes;
        } else if (name == "fly") {
            FlyPath p;
            e = parseFly(value, p);
            path.shape = p;
            ++shapes;
        } else if (name == "zoom") {
            ZoomPath p;
            e = parseZoom(value, p);
            path.shape = p;
            ++shapes;
        } else if (name == "interpolation") {
            const json::string* s = value.if_string();
            if (s && *s == "catmull-rom") path.interpolation = PathInterpolation::CatmullRom;
            else if (s && *s == "linear") path.interpolation = PathInterpolation::Linear;
            else e = "\"interpolation\" must be \"catmull-rom\" or \"linear\"";
        } else if (name == "timesteps") {
            const json::array* a = value.if_array();
            double first = 0, last = 0;
            if (!a || a->size() != 2) e = "\"timesteps\" must be [first, last]";
            else if (!(e = readNumber((*a)[0], "", "timesteps", 0.0, kMaxTimestep, first)) &&
                     !(e = readNumber((*a)[1], "", "timesteps", 0.0, kMaxTimestep, last)))
                path.timesteps = std::pair{first, last};
        } else e = "unknown path field \"" + std::string(name) + "\"";
        if (e) return *e;
    }
    if (shapes != 1) return std::string("a path needs exactly one of \"keyframes\", \"orbit\", \"fly\" or \"zoom\"");
    if (path.timesteps && std::holds_alternative<std::vector<PathKeyframe>>(path.shape))
        return std::string("\"timesteps\" is for generators; key \"timestep\" in the keyframes instead");
    return path;
}

std::size_t pathFrameCount(const CameraPath& path, double fps) {
    const double frames = (path.duration() - path.startTime()) * fps;
    if (!(frames < static_cast<double>(kMaxPathFrames))) return kMaxPathFrames;
    const auto n = static_cast<std::size_t>(std::llround(frames)) + (path.closed() ? 0 : 1);
    return std::max<std::size_t>(n, 1);
}

std::variant<std::vector<CameraSample>, std::string> samplePath(const CameraPath& path, std::size_t frames, const Box3& bounds, double aspect) {
    if (frames == 0 || frames > kMaxPathFrames) return "frames must be 1.." + std::to_string(kMaxPathFrames);
    const double duration = path.duration();
    const double start = path.startTime();
    const double span = duration - start;
    std::vector<CameraSample> out;
    out.reserve(frames);
    std::optional<glm::dvec3> previousUp;
    const double steps = path.closed() ? static_cast<double>(frames) : static_cast<double>(std::max<std::size_t>(frames - 1, 1));
    for (std::size_t k = 0; k < frames; ++k) {
        const double t = frames == 1 ? start : start + span * static_cast<double>(k) / steps;
        const RawSample r = evaluate(path, t, bounds, aspect);
        char when[64];
        std::snprintf(when, sizeof when, "at t = %.4g s (frame %zu)", t, k);
        const glm::dvec3 view = r.target - r.eye;
        const double viewLength = glm::length(view);
        if (!(viewLength > 1e-12 * std::max({glm::length(r.eye), glm::length(r.target), 1e-300})))
            return std::string("the path's eye meets its target ") + when;
        const glm::dvec3 forward = view / viewLength;
        auto orthogonal = [&](const glm::dvec3& u) { return u - glm::dot(u, forward) * forward; };
        // The keyed up, made orthogonal to the view; where the view nears it, the previous
        // frame's up carried over (parallel transport) takes over smoothly.
        // r.up is at most unit length, shorter where keyframes' ups blend towards cancelling;
        // its part orthogonal to the view is shorter still where the view nears it. That length
        // is how far the keyed up can be trusted at this frame.
        const glm::dvec3 keyed = orthogonal(r.up);
        const double keyedLength = glm::length(keyed);
        glm::dvec3 up;
        const glm::dvec3 carried = previousUp ? orthogonal(*previousUp) : glm::dvec3(0.0);
        if (glm::length(carried) > 1e-9) {
            // Turn the carried up towards the keyed one about the view axis, by the whole angle
            // where the keyed up is well defined and by less where it fades: a rotation, not a
            // linear blend, so that opposite ups roll over a few frames instead of flipping at
            // the frame where a blend would pass through zero.
            const glm::dvec3 from = glm::normalize(carried);
            const double w = std::clamp((keyedLength - 0.05) / (0.5 - 0.05), 0.0, 1.0);
            const double wSmooth = w * w * (3.0 - 2.0 * w);
            double angle = 0.0;
            if (keyedLength > 0.0) {
                const glm::dvec3 to = keyed / keyedLength;
                angle = std::atan2(glm::dot(glm::cross(from, to), forward), glm::dot(from, to));
            }
            up = rotate(from, forward, wSmooth * angle);
        } else {
            up = keyed;
        }
        if (!(glm::length(up) > 1e-9)) return std::string("the path's up vector is parallel to its view ") + when;
        up = glm::normalize(up);
        previousUp = up;
        CameraSample sample;
        sample.time = t;
        sample.camera.eye = r.eye;
        sample.camera.target = r.target;
        sample.camera.up = up;
        sample.camera.fovYDegrees = std::clamp(r.fov, 1e-3, 179.0);
        sample.timestep = static_cast<std::uint64_t>(std::llround(std::max(r.timestep, 0.0)));
        if (auto invalid = validateCamera(sample.camera)) return *invalid + " " + when;
        out.push_back(sample);
    }
    return out;
}

} // namespace glyphcast::protocol