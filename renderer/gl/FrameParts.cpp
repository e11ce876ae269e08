#include "renderer/gl/FrameParts.h"

#include <array>

namespace glyphcast::gl {

namespace detail {

DeferredShading::Settings shadeSettings(const FrameSettings& s, const ScalarColumn* column, float aoRadius, const std::vector<glm::vec3>& outline) {
    DeferredShading::Settings d;
    d.background = s.background;
    d.aoRadius = aoRadius;
    d.outline = outline;
    d.highlight = s.highlight;
    if (column) {
        d.column = true;
        d.map = s.colourMap;
        d.range = FrameRenderer::colourRangeOf(*column, s);
    }
    return d;
}

const protocol::Box3& frameBounds(const Scene& scene) {
    const auto& whole = scene.particles().whole;
    return whole ? whole->localBounds : scene.bounds();
}

float typicalRadiusOf(const Scene& scene) {
    const auto& whole = scene.particles().whole;
    return whole ? whole->typicalRadius : scene.typicalRadius();
}

std::vector<glm::vec3> cellEdges(const Scene& scene, const protocol::Camera& camera) {
    glm::dvec3 corner;
    std::array<glm::dvec3, 3> e;
    if (const auto& cell = scene.particles().cell) {
        corner = cell->corner - scene.origin();
        e = cell->edges;
    } else {
        const protocol::Box3& b = frameBounds(scene);
        if (b.empty()) return {};
        corner = b.lo;
        e = {glm::dvec3(b.hi.x - b.lo.x, 0, 0), glm::dvec3(0, b.hi.y - b.lo.y, 0), glm::dvec3(0, 0, b.hi.z - b.lo.z)};
    }
    auto at = [&](int k) { return glm::vec3(corner + double(k & 1) * e[0] + double((k >> 1) & 1) * e[1] + double((k >> 2) & 1) * e[2] - camera.eye); };
    std::vector<glm::vec3> lines;
    for (int k = 0; k < 8; ++k)
        for (int axis = 0; axis < 3; ++axis)
            if (!(k & (1 << axis))) {
                lines.push_back(at(k));
                lines.push_back(at(k | (1 << axis)));
            }
    return lines;
}

} // namespace detail

} // namespace glyphcast::gl
