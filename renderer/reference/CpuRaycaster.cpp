#include "renderer/reference/CpuRaycaster.h"

#include "renderer/view/ShadingModel.h"
#include "renderer/reference/RaySphere.h"
#include "renderer/data/Elements.h"

#include <glm/trigonometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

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


// What a pixel shows before shading: its sphere's colour, n.v (a splat: the disc mean), and
// where and which way it faces (view space), which the ambient occlusion samples from.
struct Sample {
    glm::dvec3 base{0.0};
    double nDotV = 0;
    bool splat = false;
    glm::dvec3 point{0.0}, normal{0.0};
};

// The image being drawn: view distances, ids and samples, nearest first; shaded at the end.
struct Target {
    ReferenceImage out;
    std::vector<double> depth;
    std::vector<Sample> samples;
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
        samples.resize(pixels);
        for (std::size_t i = 0; i < pixels; ++i) {
            img.rgba[4 * i + 0] = toByte(background.r);
            img.rgba[4 * i + 1] = toByte(background.g);
            img.rgba[4 * i + 2] = toByte(background.b);
            img.rgba[4 * i + 3] = 255;
        }
    }

    void write(int x, int y, double w, std::size_t id, const Sample& sample) {
        // Rows top-down, like RenderTarget::read(); GL's y runs bottom-up.
        const std::size_t idx = static_cast<std::size_t>(height - 1 - y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x);
        if (!(w < depth[idx])) return;
        depth[idx] = w;
        out.image.viewDepth[idx] = static_cast<float>(w);
        out.ids[idx] = static_cast<std::int64_t>(id);
        samples[idx] = sample;
    }

    // Every pixel drawn, shaded; `open(sample)` its ambient occlusion (nullptr: none).
    template <class Open>
    void shadeAll(const Open& open) {
        for (std::size_t idx = 0; idx < samples.size(); ++idx) {
            if (out.ids[idx] < 0) continue;
            const Sample& s = samples[idx];
            const double o = open(s);
            for (int c = 0; c < 3; ++c) {
                const float base = static_cast<float>(s.base[c]);
                const float v = s.splat ? view::shading::shadeSplatOpen(base, static_cast<float>(o)) : view::shading::shadeOpen(base, static_cast<float>(s.nDotV), static_cast<float>(o));
                out.image.rgba[4 * idx + static_cast<std::size_t>(c)] = toByte(v);
            }
        }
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
glm::dvec3 baseColour(const data::ParticleSet& set, const std::vector<data::ParticleType>& types, std::size_t i, const ReferenceSettings& settings) {
    const data::ParticleType& type = types[set.typeOf(i)];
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
                const glm::dvec2 ndc = ((at + 0.5) / v.viewport) * 2.0 - 1.0;
                const glm::dvec3 dir = glm::normalize(glm::dvec3(ndc / v.projScale, -1.0));
                t.write(static_cast<int>(at.x), static_cast<int>(at.y), w - r, id, Sample{base, 0.0, true, dir * ((w - r) / -dir.z), -dir});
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
            const double nDotV = std::clamp(glm::dot(normal, -dir), 0.0, 1.0);
            t.write(x, y, tHit * wPerT, id, Sample{base, nDotV, false, tHit * dir, normal});
        }
}

// The spheres drawn (view space), in a uniform grid, for the ambient occlusion's short rays.
class Occluders {
public:
    Occluders(std::vector<glm::dvec4> spheres, double reach) : spheres_(std::move(spheres)) {
        double rMax = 0;
        for (const glm::dvec4& s : spheres_) {
            lo_ = glm::min(lo_, glm::dvec3(s) - s.w);
            hi_ = glm::max(hi_, glm::dvec3(s) + s.w);
            rMax = std::max(rMax, s.w);
        }
        margin_ = reach + rMax;
        cell_ = std::max(margin_, 1e-9);
        for (int a = 0; a < 3; ++a) dims_[a] = spheres_.empty() ? 1 : std::clamp(static_cast<int>((hi_[a] - lo_[a]) / cell_) + 1, 1, 512);
        cells_.resize(static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2]);
        for (std::size_t i = 0; i < spheres_.size(); ++i) cells_[cellOf(cellCoords(glm::dvec3(spheres_[i])))].push_back(static_cast<std::uint32_t>(i));
    }

    // The spheres whose centres lie within margin (reach + the largest radius) of p, into `out`.
    void near(const glm::dvec3& p, std::vector<std::uint32_t>& out) const {
        out.clear();
        if (spheres_.empty()) return;
        const glm::ivec3 a = cellCoords(p - margin_), b = cellCoords(p + margin_);
        for (int z = a.z; z <= b.z; ++z)
            for (int y = a.y; y <= b.y; ++y)
                for (int x = a.x; x <= b.x; ++x)
                    for (std::uint32_t i : cells_[cellOf({x, y, z})])
                        if (glm::distance(glm::dvec3(spheres_[i]), p) <= margin_) out.push_back(i);
    }
    const glm::dvec4& sphere(std::uint32_t i) const { return spheres_[i]; }

private:
    glm::ivec3 cellCoords(const glm::dvec3& p) const {
        glm::ivec3 c;
        for (int a = 0; a < 3; ++a) c[a] = std::clamp(static_cast<int>(std::floor((p[a] - lo_[a]) / cell_)), 0, dims_[a] - 1);
        return c;
    }
    std::size_t cellOf(const glm::ivec3& c) const { return (static_cast<std::size_t>(c.z) * dims_[1] + c.y) * dims_[0] + c.x; }

    std::vector<glm::dvec4> spheres_;  // centre, radius
    glm::dvec3 lo_{std::numeric_limits<double>::infinity()}, hi_{-std::numeric_limits<double>::infinity()};
    double margin_ = 0, cell_ = 1;
    glm::ivec3 dims_{1};
    std::vector<std::vector<std::uint32_t>> cells_;
};

// The ambient occlusion of one sample: the share of `rays` cosine-weighted directions over its
// normal's hemisphere (a Hammersley set) that meet no drawn sphere (cut open as drawn) within
// `reach`. What ao.frag estimates from the depth buffer alone.
double openness(const Occluders& occluders, const View& v, const Sample& s, double reach, int rays, std::vector<std::uint32_t>& near) {
    occluders.near(s.point, near);
    const glm::dvec3 n = glm::normalize(s.normal);
    const double sign = n.z >= 0 ? 1.0 : -1.0;
    const double a = -1.0 / (sign + n.z), b = n.x * n.y * a;
    const glm::dvec3 t(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), bt(b, sign + n.y * n.y * a, -n.y);
    const double eps = 1e-6 * reach;
    const glm::dvec3 origin = s.point + n * eps;
    int open = 0;
    for (int i = 0; i < rays; ++i) {
        const double u = (i + 0.5) / rays;
        std::uint32_t bits = static_cast<std::uint32_t>(i);
        bits = (bits << 16u) | (bits >> 16u);
        bits = ((bits & 0x55555555u) << 1u) | ((bits & 0xAAAAAAAAu) >> 1u);
        bits = ((bits & 0x33333333u) << 2u) | ((bits & 0xCCCCCCCCu) >> 2u);
        bits = ((bits & 0x0F0F0F0Fu) << 4u) | ((bits & 0xF0F0F0F0u) >> 4u);
        bits = ((bits & 0x00FF00FFu) << 8u) | ((bits & 0xFF00FF00u) >> 8u);
        const double phi = 2.0 * 3.14159265358979323846 * (bits * 2.3283064365386963e-10), r = std::sqrt(u);
        const glm::dvec3 d = t * (r * std::cos(phi)) + bt * (r * std::sin(phi)) + n * std::sqrt(std::max(1.0 - u, 0.0));
        bool blocked = false;
        for (std::size_t k = 0; k < near.size() && !blocked; ++k) {
            const glm::dvec4& sp = occluders.sphere(near[k]);
            const auto hits = intersectSphere(origin - glm::dvec3(sp), d, sp.w);
            if (!hits) continue;
            double tIn = hits->tNear, tOut = hits->tFar;
            if (v.scenePlanes.cap) {  // the part of the sphere the clip keeps
                for (int p = 0; p < v.scenePlanes.count && tIn <= tOut; ++p) {
                    const glm::dvec3 pn(v.viewPlanes[p]);
                    const double den = glm::dot(pn, d), num = v.viewPlanes[p].w - glm::dot(pn, origin);
                    if (den == 0.0) {
                        if (num < 0.0) tOut = -1.0, tIn = 1.0;
                    } else if (den < 0.0) {
                        tIn = std::max(tIn, num / den);
                    } else {
                        tOut = std::min(tOut, num / den);
                    }
                }
            }
            blocked = tIn <= tOut && tOut > eps && tIn < reach;
        }
        open += blocked ? 0 : 1;
    }
    return static_cast<double>(open) / rays;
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
    std::vector<glm::dvec4> drawn;  // what the ambient occlusion's rays may meet
    const std::vector<data::ParticleType> types = data::restyledTypes(set.types, settings.look);
    for (std::size_t i = 0; i < set.size(); ++i) {
        const std::uint32_t type = set.typeOf(i);
        if ((settings.hiddenTypes[type >> 5] >> (type & 31u)) & 1u) continue;
        const glm::vec3 p = set.positionOf(i);
        const glm::dvec3 c = v.rotation * (glm::dvec3(p) - camera.eye);
        // As the GPU has it: a type's radius from the restyled table, an own radius scaled in float.
        const float r = set.radii.empty() ? types[type].radius : set.radii[i] * static_cast<float>(settings.look.radiusScale);
        drawSphere(target, v, p, c, r, i, baseColour(set, types, i, settings));
        if (settings.ambientOcclusion && !clippedByCentre(v, p, r, false)) drawn.emplace_back(c, r);
    }
    if (!settings.ambientOcclusion) {
        target.shadeAll([](const Sample&) { return 1.0; });
        return std::move(target.out);
    }
    const double reach = settings.aoRadius > 0 ? settings.aoRadius : view::shading::kAoReachRadii * set.typicalRadius();
    const Occluders occluders(std::move(drawn), reach);
    std::vector<double> open(target.samples.size(), 1.0);
    // Rows split over threads: each pixel's rays are its own.
    const unsigned threads = std::max(1u, std::min(16u, std::thread::hardware_concurrency()));
    std::vector<std::thread> pool;
    for (unsigned k = 0; k < threads; ++k)
        pool.emplace_back([&, k] {
            std::vector<std::uint32_t> near;
            for (std::size_t idx = k; idx < open.size(); idx += threads)
                if (target.out.ids[idx] >= 0) open[idx] = openness(occluders, v, target.samples[idx], reach, settings.aoRays, near);
        });
    for (std::thread& t : pool) t.join();
    const Sample* first = target.samples.data();
    target.shadeAll([&](const Sample& s) { return open[static_cast<std::size_t>(&s - first)]; });
    return std::move(target.out);
}

} // namespace glyphcast::reference