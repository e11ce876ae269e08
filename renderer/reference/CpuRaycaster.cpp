#include "renderer/reference/CpuRaycaster.h"

#include "renderer/view/ShadingModel.h"
#include "renderer/reference/RaySphere.h"

#include <glm/trigonometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace glyphcast::reference {
namespace {

// Tangent slopes (u / w) of the circle (u, w, r) seen from the origin; see sphere.vert.
void tangentSlopes(double u, double w, double r, double& lo, double& hi) {
    const double t = std::sqrt(std::max(u * u + w * w - r * r, 0.0));
    const double denLo = w * t + u * r, denHi = w * t - u * r;
    lo = denLo > 0 ? (u * t - w * r) / denLo : -1e300;
    hi = denHi > 0 ? (u * t + w * r) / denHi : 1e300;
}

std::uint8_t toByte(double v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); }


// The image being drawn: colours, view distances and ids, nearest first.
struct Target {
    ReferenceImage out;
    std::vector<double> depth;
    int width = 0, height = 0;

    Target(int w, int h, const glm::dvec3& background) : width(w), height(h) {
        view::Image& img = out.image;
        img.width = w;
        img.height = h;
        const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
        img.rgba.resize(pixels * 4);
        img.viewDepth.assign(pixels, std::numeric_limits<float>::infinity());
        out.ids.assign(pixels, -1);
        depth.assign(pixels, std::numeric_limits<double>::infinity());
        for (std::size_t i = 0; i < pixels; ++i) {
            img.rgba[4 * i + 0] = toByte(background.r);
            img.rgba[4 * i + 1] = toByte(background.g);
            img.rgba[4 * i + 2] = toByte(background.b);
            img.rgba[4 * i + 3] = 255;
        }
    }

    void write(int x, int y, double w, std::size_t id, const glm::dvec3& colour) {
        // Rows top-down, like RenderTarget::read(); GL's y runs bottom-up.
        const std::size_t idx = static_cast<std::size_t>(height - 1 - y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x);
        if (!(w < depth[idx])) return;
        depth[idx] = w;
        out.image.viewDepth[idx] = static_cast<float>(w);
        out.ids[idx] = static_cast<std::int64_t>(id);
        for (int c = 0; c < 3; ++c) out.image.rgba[4 * idx + static_cast<std::size_t>(c)] = toByte(colour[c]);
    }
};

// The view: the camera's rotation, the projection and the near plane.
struct View {
    glm::dmat3 rotation;
    glm::dvec2 projScale, viewport;
    double nearPlane = 0;
    double splatThresholdPx = 0;
    protocol::ClipPlanes scenePlanes;  // the clip in the set's frame
    std::array<glm::vec4, protocol::kMaxClipPlanes> sceneFloat{};  // the same as the GPU has them
    std::array<glm::dvec4, protocol::kMaxClipPlanes> viewPlanes{};  // in view space (eye at 0)
};

// The GPU's test by centre (common.glsl glyphClipped), in its float arithmetic, so a centre
// lies on the same side of an axis plane in both (a free plane's may differ within rounding).
bool clippedByCentre(const View& v, const glm::vec3& p, double r, bool splat) {
    for (int k = 0; k < v.scenePlanes.count; ++k) {
        const float reach = v.scenePlanes.cap && !splat ? static_cast<float>(r) : 0.0f;
        const glm::vec4& plane = v.sceneFloat[k];
        if (plane.x * p.x + plane.y * p.y + plane.z * p.z > plane.w + reach) return true;
    }
    return false;
}

// common.glsl clipRay in double: the ray's part inside every plane, and the planes at its ends.
bool clipRay(const View& v, const glm::dvec3& dir, double& tIn, double& tOut, int& inPlane, int& outPlane) {
    inPlane = outPlane = -1;
    for (int k = 0; k < v.scenePlanes.count; ++k) {
        const glm::dvec3 n(v.viewPlanes[k]);
        const double den = glm::dot(n, dir);
        if (den == 0.0) {
            if (v.viewPlanes[k].w < 0.0) return false;
            continue;
        }
        const double t = v.viewPlanes[k].w / den;
        if (den < 0.0 && t > tIn) {
            tIn = t;
            inPlane = k;
        } else if (den > 0.0 && t < tOut) {
            tOut = t;
            outPlane = k;
        }
    }
    return tIn <= tOut;
}

// Particle i's colour before shading: its type's or its own, or the colour map of its scalar.
glm::dvec3 baseColour(const data::ParticleSet& set, std::size_t i, const ReferenceSettings& settings) {
    const data::ParticleType& type = set.types[set.typeOf(i)];
    glm::dvec3 base = set.colours.empty() ? glm::dvec3(type.colour) / 255.0 : glm::dvec3(set.colours[i]) / 255.0;
    if (set.attribute) {
        const glm::dvec2 range = settings.colourRange.value_or(glm::dvec2(set.attribute->min, set.attribute->max));
        base = view::colourOf(settings.colourMap, set.attribute->values[i], range.x, range.y);
    }
    return base;
}

// One sphere (view-space centre c, radius r): a splat when narrower than the threshold, else
// ray cast at the centre of every pixel of its projected box.
void drawSphere(Target& t, const View& v, const glm::vec3& p, const glm::dvec3& c, double r, std::size_t id, const glm::dvec3& base) {
    const double w = -c.z;
    if (!(r > 0) || w + r <= v.nearPlane) return;
    bool splat = false;
    glm::dvec2 lo(-1.0), hi(1.0);
    if (w - r > v.nearPlane) {
        tangentSlopes(c.x, w, r, lo.x, hi.x);
        tangentSlopes(c.y, w, r, lo.y, hi.y);
        lo *= v.projScale;
        hi *= v.projScale;
        const glm::dvec2 extent = (hi - lo) * 0.5 * v.viewport;
        splat = std::max(extent.x, extent.y) < v.splatThresholdPx;
        if (splat && clippedByCentre(v, p, r, true)) return;
        if (splat) {
            const glm::dvec2 at = glm::floor((glm::dvec2(c.x, c.y) / w * v.projScale * 0.5 + 0.5) * v.viewport);
            if (at.x >= 0 && at.y >= 0 && at.x < t.width && at.y < t.height) {
                glm::dvec3 colour;
                for (int k = 0; k < 3; ++k) colour[k] = view::shading::shadeSplat(static_cast<float>(base[k]));
                t.write(static_cast<int>(at.x), static_cast<int>(at.y), w - r, id, colour);
            }
            return;
        }
    }
    if (clippedByCentre(v, p, r, false)) return;
    // Pixels whose centres fall inside the projected box.
    const int x0 = std::max(0, static_cast<int>(std::floor((lo.x * 0.5 + 0.5) * t.width - 0.5)));
    const int x1 = std::min(t.width - 1, static_cast<int>(std::ceil((hi.x * 0.5 + 0.5) * t.width - 0.5)));
    const int y0 = std::max(0, static_cast<int>(std::floor((lo.y * 0.5 + 0.5) * t.height - 0.5)));
    const int y1 = std::min(t.height - 1, static_cast<int>(std::ceil((hi.y * 0.5 + 0.5) * t.height - 0.5)));
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
            const glm::dvec2 ndc = (glm::dvec2(x + 0.5, y + 0.5) / v.viewport) * 2.0 - 1.0;
            const glm::dvec3 dir = glm::normalize(glm::dvec3(ndc / v.projScale, -1.0));
            const auto hits = intersectSphere(-c, dir, r);
            if (!hits) continue;
            double tNear = hits->tNear, tFar = hits->tFar;
            int inPlane = -1, outPlane = -1;
            if (v.scenePlanes.cap && !clipRay(v, dir, tNear, tFar, inPlane, outPlane)) continue;
            const double wPerT = -dir.z;
            double tHit = tNear, facing = 1.0;
            int plane = inPlane;
            if (tHit * wPerT < v.nearPlane) {
                tHit = tFar;
                facing = -1.0;
                plane = outPlane;
                if (tHit * wPerT < v.nearPlane) continue;
            }
            const glm::dvec3 normal = facing * (plane >= 0 ? glm::dvec3(v.viewPlanes[plane]) : (-c + tHit * dir) / r);
            const double nDotV = glm::dot(normal, -dir);
            glm::dvec3 colour;
            for (int k = 0; k < 3; ++k) colour[k] = view::shading::shade(static_cast<float>(base[k]), static_cast<float>(nDotV));
            t.write(x, y, tHit * wPerT, id, colour);
        }
}

} // namespace

ReferenceImage renderReference(const data::ParticleSet& set, const protocol::Camera& worldCamera, int width, int height, const ReferenceSettings& settings) {
    protocol::Camera camera = worldCamera;  // in the set's own frame, as the GPU renderer works
    camera.eye -= set.origin;
    camera.target -= set.origin;
    Target target(width, height, settings.background);
    View v;
    v.rotation = protocol::viewRotation(camera);
    const double tanHalf = std::tan(glm::radians(camera.fovYDegrees) * 0.5);
    const double aspect = static_cast<double>(width) / height;
    v.projScale = glm::dvec2(1.0 / (aspect * tanHalf), 1.0 / tanHalf);
    v.nearPlane = settings.nearPlane > 0 ? settings.nearPlane : protocol::fitClipRange(camera, set.localSphereBounds()).nearPlane;
    v.viewport = glm::dvec2(width, height);
    v.splatThresholdPx = settings.splatThresholdPx;
    v.scenePlanes = protocol::shifted(protocol::clipPlanes(settings.clip), set.origin);
    for (int k = 0; k < v.scenePlanes.count; ++k) {
        const protocol::ClipPlane& plane = v.scenePlanes.planes[k];
        v.sceneFloat[k] = glm::vec4(glm::vec3(plane.normal), static_cast<float>(plane.offset));
        v.viewPlanes[k] = glm::dvec4(v.rotation * plane.normal, plane.offset - glm::dot(plane.normal, camera.eye));
    }
    for (std::size_t i = 0; i < set.size(); ++i) {
        const std::uint32_t type = set.typeOf(i);
        if ((settings.hiddenTypes[type >> 5] >> (type & 31u)) & 1u) continue;
        const glm::vec3 p = set.positionOf(i);
        drawSphere(target, v, p, v.rotation * (glm::dvec3(p) - camera.eye), set.radiusOf(i), i, baseColour(set, i, settings));
    }
    return std::move(target.out);
}

} // namespace glyphcast::reference