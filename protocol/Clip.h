#pragma once

// Clipping of the view (docs/RENDERING.md "Clip"): an axis-aligned slab and a free plane, in
// world coordinates, which keep what lies inside them; spheres are removed whole (by their
// centres) or cut open with a flat cap where a plane crosses them. Part of the view state that
// the socket's settings, /api/render, /api/jobs and glyphcast-render all take.

#include "protocol/Box3.h"

#include <glm/vec3.hpp>

#include <array>
#include <optional>
#include <string>
#include <variant>

namespace boost::json {
class value;
}

namespace glyphcast::protocol {

// Keeps lo <= p[axis] <= hi.
struct ClipSlab {
    int axis = 0;  // 0 x, 1 y, 2 z
    double lo = 0, hi = 0;
    bool operator==(const ClipSlab&) const = default;
};

// Keeps dot(normal, p) <= offset: the side the normal points away from (normal of length 1).
struct ClipPlane {
    glm::dvec3 normal{0.0, 0.0, 1.0};
    double offset = 0;
    bool operator==(const ClipPlane&) const = default;
};

struct Clip {
    std::optional<ClipSlab> slab;
    std::optional<ClipPlane> plane;
    bool cap = false;  // false: a sphere whose centre lies outside is removed whole; true: cut open
    bool active() const { return slab || plane; }
    bool operator==(const Clip&) const = default;
};

// The half-spaces a clip keeps (dot(normal, p) <= offset each): the slab's two, then the plane.
inline constexpr int kMaxClipPlanes = 3;
struct ClipPlanes {
    std::array<ClipPlane, kMaxClipPlanes> planes{};
    int count = 0;
    bool cap = false;
};
ClipPlanes clipPlanes(const Clip& clip);
// The same planes in a frame whose origin lies at `origin` (a scene's own frame: p - origin).
ClipPlanes shifted(const ClipPlanes& planes, const glm::dvec3& origin);
// Whether the box lies wholly outside one of the planes (so nothing in it is kept).
bool outside(const ClipPlanes& planes, const Box3& box);

// {"slab": {"axis": "x"|"y"|"z", "range": [lo, hi]} | null, "plane": {"normal": [x, y, z],
// "offset": d} | null, "cap": true|false}, every field optional; null is no clip. Finite
// numbers, lo <= hi, a normal that is not zero (it is normalised). Never throws.
using ClipParseResult = std::variant<Clip, std::string>;
ClipParseResult readClip(const boost::json::value& v);
// The JSON text of readClip's form ("null" without a slab or plane).
std::string clipToJson(const Clip& clip);

} // namespace glyphcast::protocol
