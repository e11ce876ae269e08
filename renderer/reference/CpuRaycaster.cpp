#include "renderer/reference/CpuRaycaster.h"

#include "renderer/ShadingModel.h"
#include "renderer/reference/RaySphere.h"

#include <glm/trigonometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace glyphcast {
namespace {

// Tangent slopes (u / w) of the circle (u, w, r) seen from the origin; see sphere.vert.
void tangentSlopes(double u, double w, double r, double& lo, double& hi) {
    const double t = std::sqrt(std::max(u * u + w * w - r * r, 0.0));
    const double denLo = w * t + u * r, denHi = w * t - u * r;
    lo = denLo > 0 ? (u * t - w * r) / denLo : -1e300;
    hi = denHi > 0 ? (u * t + w * r) / denHi : 1e300;
}

std::uint8_t toByte(double v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); }

glm::dvec3 viridis(double t) {
    const glm::dvec3 c0(0.2777273272234177, 0.005407344544966578, 0.3340998053353061);
    const glm::dvec3 c1(0.1050930431085774, 1.404613529898575, 1.384590162594685);
    const glm::dvec3 c2(-0.3308618287255563, 0.214847559468213, 0.09509516302823659);
    const glm::dvec3 c3(-4.634230498983486, -5.799100973351585, -19.33244095627987);
    const glm::dvec3 c4(6.228269936347081, 14.17993336680509, 56.69055260068105);
    const glm::dvec3 c5(4.776384997670288, -13.74514537774601, -65.35303263337234);
    const glm::dvec3 c6(-5.435455855934631, 4.645852612178535, 26.3124352495832);
    return c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * (c5 + t * c6)))));
}

} // namespace

ReferenceImage renderReference(const ParticleSet& set, const Camera& worldCamera, int width, int height, const ReferenceSettings& settings) {
    Camera camera = worldCamera;  // in the set's own frame, as the GPU renderer works
    camera.eye -= set.origin;
    camera.target -= set.origin;
    ReferenceImage out;
    Image& img = out.image;
    img.width = width;
    img.height = height;
    const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    img.rgba.resize(pixels * 4);
    img.viewDepth.assign(pixels, std::numeric_limits<float>::infinity());
    out.ids.assign(pixels, -1);
    std::vector<double> depth(pixels, std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < pixels; ++i) {
        img.rgba[4 * i + 0] = toByte(settings.background.r);
        img.rgba[4 * i + 1] = toByte(settings.background.g);
        img.rgba[4 * i + 2] = toByte(settings.background.b);
        img.rgba[4 * i + 3] = 255;
    }

    const glm::dmat3 rotation = viewRotation(camera);
    const double tanHalf = std::tan(glm::radians(camera.fovYDegrees) * 0.5);
    const double aspect = static_cast<double>(width) / height;
    const glm::dvec2 projScale(1.0 / (aspect * tanHalf), 1.0 / tanHalf);
    const double nearPlane = settings.nearPlane > 0 ? settings.nearPlane : fitClipRange(camera, set.localSphereBounds()).nearPlane;
    const glm::dvec2 viewport(width, height);

    auto write = [&](int x, int y, double w, std::size_t id, const glm::dvec3& colour) {
        // Rows top-down, like RenderTarget::read(); GL's y runs bottom-up.
        const std::size_t idx = static_cast<std::size_t>(height - 1 - y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x);
        if (!(w < depth[idx])) return;
        depth[idx] = w;
        img.viewDepth[idx] = static_cast<float>(w);
        out.ids[idx] = static_cast<std::int64_t>(id);
        for (int c = 0; c < 3; ++c) img.rgba[4 * idx + static_cast<std::size_t>(c)] = toByte(colour[c]);
    };

    for (std::size_t i = 0; i < set.size(); ++i) {
        const glm::dvec3 c = rotation * (glm::dvec3(set.positionOf(i)) - camera.eye);
        const double r = set.radiusOf(i);
        const ParticleType& type = set.types[set.typeOf(i)];
        glm::dvec3 base = set.colours.empty() ? glm::dvec3(type.colour) / 255.0 : glm::dvec3(set.colours[i]) / 255.0;
        if (set.attribute) {
            const double range = set.attribute->max - set.attribute->min;
            const double v = set.attribute->values[i];
            base = std::isnan(v) ? glm::dvec3(0.5) : viridis(range > 0 ? std::clamp((v - set.attribute->min) / range, 0.0, 1.0) : 0.5);
        }
        const double w = -c.z;
        if (!(r > 0) || w + r <= nearPlane) continue;
        glm::dvec2 lo(-1.0), hi(1.0);
        if (w - r > nearPlane) {
            tangentSlopes(c.x, w, r, lo.x, hi.x);
            tangentSlopes(c.y, w, r, lo.y, hi.y);
            lo *= projScale;
            hi *= projScale;
            const glm::dvec2 extent = (hi - lo) * 0.5 * viewport;
            if (std::max(extent.x, extent.y) < settings.splatThresholdPx) {
                const glm::dvec2 p = glm::floor((glm::dvec2(c.x, c.y) / w * projScale * 0.5 + 0.5) * viewport);
                if (p.x >= 0 && p.y >= 0 && p.x < width && p.y < height) {
                    glm::dvec3 colour;
                    for (int k = 0; k < 3; ++k) colour[k] = shading::shadeSplat(static_cast<float>(base[k]));
                    write(static_cast<int>(p.x), static_cast<int>(p.y), w - r, i, colour);
                }
                continue;
            }
        }
        // Pixels whose centres fall inside the projected box.
        const int x0 = std::max(0, static_cast<int>(std::floor((lo.x * 0.5 + 0.5) * width - 0.5)));
        const int x1 = std::min(width - 1, static_cast<int>(std::ceil((hi.x * 0.5 + 0.5) * width - 0.5)));
        const int y0 = std::max(0, static_cast<int>(std::floor((lo.y * 0.5 + 0.5) * height - 0.5)));
        const int y1 = std::min(height - 1, static_cast<int>(std::ceil((hi.y * 0.5 + 0.5) * height - 0.5)));
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const glm::dvec2 ndc = (glm::dvec2(x + 0.5, y + 0.5) / viewport) * 2.0 - 1.0;
                const glm::dvec3 dir = glm::normalize(glm::dvec3(ndc / projScale, -1.0));
                const auto hits = intersectSphere(-c, dir, r);
                if (!hits) continue;
                const double wPerT = -dir.z;
                double t = hits->tNear, facing = 1.0;
                if (t * wPerT < nearPlane) {
                    t = hits->tFar;
                    facing = -1.0;
                    if (t * wPerT < nearPlane) continue;
                }
                const glm::dvec3 normal = facing * (-c + t * dir) / r;
                const double nDotV = glm::dot(normal, -dir);
                glm::dvec3 colour;
                for (int k = 0; k < 3; ++k) colour[k] = shading::shade(static_cast<float>(base[k]), static_cast<float>(nDotV));
                write(x, y, t * wPerT, i, colour);
            }
    }
    return out;
}

} // namespace glyphcast
