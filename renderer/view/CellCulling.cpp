#include "renderer/view/CellCulling.h"

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace glyphcast::view {

Frustum makeFrustum(const protocol::Camera& camera, double nearPlane, double aspect) {
    const protocol::CameraFrame f = protocol::cameraFrame(camera);
    const double tanY = std::tan(glm::radians(camera.fovYDegrees) * 0.5);
    const double tanX = tanY * aspect;
    Frustum fr;
    fr.eye = camera.eye;
    fr.forward = f.forward;
    fr.nearPlane = nearPlane;
    // x <= tanX w  <=>  dot(tanX forward - right, p - eye) >= 0, and likewise for the others.
    fr.sides = {tanX * f.forward + f.right, tanX * f.forward - f.right, tanY * f.forward + f.up, tanY * f.forward - f.up};
    return fr;
}

BoxClass classifyBox(const Frustum& fr, const protocol::Box3& box) {
    if (box.empty()) return BoxClass::Outside;
    // For each plane, the corner farthest along its normal decides "all outside".
    for (const glm::dvec3& n : fr.sides) {
        const glm::dvec3 p(n.x >= 0 ? box.hi.x : box.lo.x, n.y >= 0 ? box.hi.y : box.lo.y, n.z >= 0 ? box.hi.z : box.lo.z);
        if (glm::dot(n, p - fr.eye) < 0.0) return BoxClass::Outside;
    }
    const glm::dvec3& f = fr.forward;
    const glm::dvec3 farthest(f.x >= 0 ? box.hi.x : box.lo.x, f.y >= 0 ? box.hi.y : box.lo.y, f.z >= 0 ? box.hi.z : box.lo.z);
    if (glm::dot(f, farthest - fr.eye) <= fr.nearPlane) return BoxClass::Outside;  // behind the near plane
    const glm::dvec3 nearest(f.x >= 0 ? box.lo.x : box.hi.x, f.y >= 0 ? box.lo.y : box.hi.y, f.z >= 0 ? box.lo.z : box.hi.z);
    if (glm::dot(f, nearest - fr.eye) <= fr.nearPlane || box.contains(fr.eye)) return BoxClass::NearOrInside;
    return BoxClass::Testable;
}

double distanceToBox(const glm::dvec3& eye, const protocol::Box3& box) {
    const glm::dvec3 d = glm::max(glm::max(box.lo - eye, eye - box.hi), glm::dvec3(0.0));
    return glm::length(d);
}

void CellOrder::update(const std::vector<protocol::Box3>& boxes, const glm::dvec3& eye) {
    if (order_.size() != boxes.size()) {
        order_.resize(boxes.size());
        std::iota(order_.begin(), order_.end(), 0u);
    }
    key_.resize(boxes.size());
    for (std::size_t i = 0; i < boxes.size(); ++i) key_[i] = boxes[i].empty() ? INFINITY : distanceToBox(eye, boxes[i]);
    std::stable_sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) { return key_[a] < key_[b]; });
}

} // namespace glyphcast::view