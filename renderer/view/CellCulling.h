#pragma once

// Cell-level view math, GL-free: frustum culling of cell boxes, the cells that must never be
// culled by an occlusion test, and a front-to-back cell order kept across frames.

#include "protocol/Box3.h"
#include "protocol/Camera.h"

#include <glm/vec4.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace glyphcast::view {

// The view frustum in world space: inward plane normals through the eye (left, right,
// bottom, top) and the near plane. No far plane: depth is reversed and infinite.
struct Frustum {
    glm::dvec3 eye{0.0};
    glm::dvec3 forward{0.0, 0.0, -1.0};
    double nearPlane = 0.0;
    std::array<glm::dvec3, 4> sides{};  // dot(side, p - eye) >= 0 inside
};

Frustum makeFrustum(const protocol::Camera& camera, double nearPlane, double aspect);

enum class BoxClass : std::uint8_t {
    Outside,      // entirely outside the frustum: culled
    NearOrInside, // holds the eye or crosses the near plane: always visible, never tested
    Testable,     // in front of the near plane, (partly) inside the frustum: test for occlusion
};

BoxClass classifyBox(const Frustum& frustum, const protocol::Box3& box);

// Distance from the eye to the nearest point of the box (0 inside it).
double distanceToBox(const glm::dvec3& eye, const protocol::Box3& box);

// A front-to-back order of cells. update() re-sorts the previous order with a stable sort, so
// an order that is nearly right (the usual case between frames) stays cheap and ties keep
// their order.
class CellOrder {
public:
    void update(const std::vector<protocol::Box3>& boxes, const glm::dvec3& eye);
    const std::vector<std::uint32_t>& order() const { return order_; }

private:
    std::vector<std::uint32_t> order_;
    std::vector<double> key_;
};

} // namespace glyphcast::view