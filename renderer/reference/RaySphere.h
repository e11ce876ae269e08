#pragma once

// Ray/sphere intersection in the sphere's own frame, with the cancellation-free quadratic of
// Haines et al., "Precision Improvements for Ray/Sphere Intersection" (Ray Tracing Gems,
// 2019, ch. 7). The GLSL in renderer/shaders/sphere.frag is the same computation in float;
// this template lets tests run it in float and double and compare.

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <cmath>
#include <optional>

namespace glyphcast::reference {

template <class T>
struct RayHits {
    T tNear;  // smaller root: where the ray enters (negative when the origin is inside)
    T tFar;
};

// `f` = ray origin minus sphere centre, `d` = unit ray direction, `r` = radius.
template <class T>
std::optional<RayHits<T>> intersectSphere(const glm::vec<3, T>& f, const glm::vec<3, T>& d, T r) {
    const T b = -glm::dot(f, d);
    const glm::vec<3, T> l = f + b * d;  // centre-to-ray offset, perpendicular to d
    const T ll = glm::length(l);
    const T disc = (r - ll) * (r + ll);  // r^2 - |l|^2 without squaring |l| first
    if (disc < T(0)) return std::nullopt;
    const T q = b + std::copysign(std::sqrt(disc), b);
    const T c = glm::dot(f, f) - r * r;
    const T t0 = q != T(0) ? c / q : T(0);
    const T t1 = q;
    return RayHits<T>{std::min(t0, t1), std::max(t0, t1)};
}

} // namespace glyphcast::reference