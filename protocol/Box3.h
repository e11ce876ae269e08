#pragma once

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace glyphcast::protocol {

// Axis-aligned box in world units, in double precision so that bounds of data far from the
// origin (1e7 and beyond) keep their extent. An empty box has lo > hi.
struct Box3 {
    glm::dvec3 lo{std::numeric_limits<double>::infinity()};
    glm::dvec3 hi{-std::numeric_limits<double>::infinity()};

    bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
    void extend(const glm::dvec3& p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    void extend(const Box3& b) {
        if (b.empty()) return;
        extend(b.lo);
        extend(b.hi);
    }
    Box3 inflated(double by) const {
        if (empty()) return *this;
        return Box3{lo - glm::dvec3(by), hi + glm::dvec3(by)};
    }
    glm::dvec3 centre() const { return 0.5 * (lo + hi); }
    glm::dvec3 size() const { return empty() ? glm::dvec3(0.0) : hi - lo; }
    double diagonal() const {
        const glm::dvec3 s = size();
        return std::sqrt(s.x * s.x + s.y * s.y + s.z * s.z);
    }
    glm::dvec3 corner(int i) const {
        return {(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z};
    }
    bool contains(const glm::dvec3& p) const {
        return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
    }
};

} // namespace glyphcast::protocol