#include "renderer/cpu/RayCaster.h"

#include "renderer/cpu/Parallel.h"
#include "renderer/cpu/Simd.h"
#include "renderer/cpu/TileOrder.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

namespace glyphcast::cpu {
namespace {

using namespace simd;

constexpr int kTile = 8;  // a tile is kTile x kTile pixels: a row of it is one 8-lane vector
constexpr std::uint32_t kNoHit = 0xffffffffu;
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kStackDepth = 512;
// Relative slack of a sphere's slopes against the tile's rays' (float rounding of both).
constexpr float kSlack = 1e-5f;

// One plane of a tile's frustum or its far bound, as the node test reads it: value = n . P - offset
// with P the corner of a child's box farthest along n (`corner`: each axis' float index into a
// Node, its lo or hi row).
struct BoxPlane {
    float n[3];
    int corner[3];
    float offset;
};

// `grow`: every box grown by this much; `margin`: slack relative to the magnitudes the float
// arithmetic meets (the eye's offset, and coordinates up to `scale`).
BoxPlane boxPlane(const glm::vec3& n, const glm::dvec3& eye, float grow, float margin, float scale) {
    BoxPlane p;
    const double dot = static_cast<double>(n.x) * eye.x + static_cast<double>(n.y) * eye.y + static_cast<double>(n.z) * eye.z;
    const float l1 = std::abs(n.x) + std::abs(n.y) + std::abs(n.z);
    for (int a = 0; a < 3; ++a) {
        p.n[a] = n[a];
        p.corner[a] = n[a] > 0.0f ? 24 + 8 * a : 8 * a;  // hi[a] or lo[a] (Node's float layout)
    }
    p.offset = static_cast<float>(dot - static_cast<double>(grow * l1)) - margin * (static_cast<float>(std::abs(dot)) + l1 * scale);
    return p;
}

F8 planeValue(const BoxPlane& p, const float* node) {
    return fmadd(splat(p.n[0]), load(node + p.corner[0]), fmadd(splat(p.n[1]), load(node + p.corner[1]), splat(p.n[2]) * load(node + p.corner[2]))) -
           splat(p.offset);
}

// The frame's constants, shared by every thread.
struct Frame {
    const SphereTree& tree;
    const data::ParticleSet& set;
    const CastLook& look;
    const view::ViewParams& v;
    bool normals;
    view::GBufferLayers& out;
    const ShadeSettings* shade;
    view::Image* image;
    int width, height, tilesX, tilesY;
    glm::vec3 axis[3];     // the view's axes in the scene's frame: view x = axis[0] . (p - eye)
    glm::dvec3 eye;        // in the scene's frame
    float margin;          // relative slack of the box tests (float rounding of large coordinates)
    float sceneScale;      // the largest coordinate's magnitude the boxes hold
    bool quantized;
    // A slope's pixel coordinate: x = slope toPixel.x + toPixel.z (pixel centres at integers),
    // y likewise with .y and .w.
    glm::vec4 toPixel;
    const float* typeRadius;
    const std::uint32_t* hidden;
};

// A tile's rays and what they hit so far, a row a vector. Lanes outside the image hold a best
// distance of 0, which no hit beats: they are never written and never keep the tile open.
struct alignas(32) Tile {
    F8 dx[kTile], dy[kTile], dz[kTile];
    F8 bestW[kTile];
    I8 bestId[kTile];
    F8 nx[kTile], ny[kTile], nz[kTile];
    int x0 = 0, y0 = 0, rows = 0, cols = 0;
    alignas(32) float slopeX[kTile];  // of the columns' pixel centres
    float slopeY[kTile];              // and the rows'
};

struct StackEntry {
    std::uint32_t child, meta;
    float key;  // the nearest view distance of its box
};

struct Worker {
    const Frame& f;
    CastStats stats;
    StackEntry stack[kStackDepth];

    // The ray through pixel (x, y)'s centre, as common.glsl's pixelRay.
    glm::vec2 slopes(int x, int y) const {
        const glm::vec2 ndc = (glm::vec2(static_cast<float>(x), static_cast<float>(y)) + 0.5f) / glm::vec2(f.v.viewport) * 2.0f - 1.0f;
        return ndc / f.v.projScale;
    }

    void setUp(Tile& t, int tx, int ty) const {
        t.x0 = tx * kTile;
        t.y0 = ty * kTile;
        t.cols = std::min(kTile, f.width - t.x0);
        t.rows = std::min(kTile, f.height - t.y0);
        for (int k = 0; k < kTile; ++k) {
            t.slopeX[k] = slopes(t.x0 + k, 0).x;
            t.slopeY[k] = slopes(0, t.y0 + k).y;
        }
        // common.glsl's pixelRay: normalize(vec3(slope, -1)).
        const F8 sx = load(t.slopeX);
        for (int r = 0; r < kTile; ++r) {
            const F8 sy = splat(t.slopeY[r]);
            const F8 inv = splat(1.0f) / sqrt(fmadd(sx, sx, fmadd(sy, sy, splat(1.0f))));
            t.dx[r] = sx * inv;
            t.dy[r] = sy * inv;
            t.dz[r] = splat(0.0f) - inv;
            const bool rowIn = r < t.rows;
            t.bestW[r] = select(laneMask(rowIn ? (1 << t.cols) - 1 : 0), splat(kInf), splat(0.0f));
            t.bestId[r] = splatI(kNoHit);
            t.nx[r] = t.ny[r] = t.nz[r] = splat(0.0f);
        }
    }

    static float tileFar(const Tile& t) {
        F8 m = t.bestW[0];
        for (int r = 1; r < kTile; ++r) m = max(m, t.bestW[r]);
        return hmax(m);
    }

    void castTile(int tx, int ty) {
        Tile t;
        setUp(t, tx, ty);
        ++stats.tiles;
        // The tile's frustum: four planes through the eye and its outermost rays, widened a hair.
        const float widen = 1e-6f;
        const float s0 = t.slopeX[0] - widen * (1.0f + std::abs(t.slopeX[0])), s1 = t.slopeX[t.cols - 1] + widen * (1.0f + std::abs(t.slopeX[t.cols - 1]));
        const float u0 = t.slopeY[0] - widen * (1.0f + std::abs(t.slopeY[0])), u1 = t.slopeY[t.rows - 1] + widen * (1.0f + std::abs(t.slopeY[t.rows - 1]));
        const glm::vec3 &ax = f.axis[0], &ay = f.axis[1], &az = f.axis[2];
        const float grow = f.look.boxGrow;
        const float m = f.margin, scale = f.sceneScale;
        const BoxPlane planes[4] = {boxPlane(ax + s0 * az, f.eye, grow, m, scale), boxPlane(-ax - s1 * az, f.eye, grow, m, scale),
                                    boxPlane(ay + u0 * az, f.eye, grow, m, scale), boxPlane(-ay - u1 * az, f.eye, grow, m, scale)};
        // The far bound: w = -az . (p - eye), nearest over a (grown) box at its corner farthest
        // along az: az . eye - grow |az|_1 - az . P, the negated plane value.
        const BoxPlane toward = boxPlane(az, f.eye, grow, 0.0f, scale);
        const float wSlack = f.margin * (static_cast<float>(glm::length(f.eye)) + f.sceneScale) * 4.0f;
        const auto& nodes = f.tree.nodes();
        float far = tileFar(t);
        int top = 0;
        stack[top++] = {f.tree.root(), SphereTree::kInner, 0.0f};
        while (top > 0) {
            const StackEntry e = stack[--top];
            if (e.key > far) continue;
            if (SphereTree::leafCount(e.meta) != SphereTree::kInner) {
                castLeaf(t, e.child, e.meta);
                far = tileFar(t);
                continue;
            }
            ++stats.nodes;
            const float* node = reinterpret_cast<const float*>(&nodes[e.child]);
            M8 in = planeValue(planes[0], node) >= splat(0.0f);
            for (int p = 1; p < 4; ++p) in = in & (planeValue(planes[p], node) >= splat(0.0f));
            const F8 nearW = splat(0.0f) - planeValue(toward, node);
            in = in & (nearW <= splat(far + wSlack));
            int hits = bits(in);
            if (!hits) continue;
            alignas(32) float keys[8];
            store(keys, nearW);
            const SphereTree::Node& n = nodes[e.child];
            // Farthest pushed first, so the nearest is taken next.
            StackEntry found[8];
            int count = 0;
            while (hits) {
                const int k = std::countr_zero(static_cast<unsigned>(hits));
                hits &= hits - 1;
                StackEntry s{n.child[k], n.meta[k], keys[k] - wSlack};
                int j = count++;
                while (j > 0 && found[j - 1].key < s.key) {
                    found[j] = found[j - 1];
                    --j;
                }
                found[j] = s;
            }
            if (top + count > kStackDepth) std::abort();  // a tree is at most a few dozen levels deep
            for (int j = 0; j < count; ++j) {
                prefetch(found[j]);
                stack[top++] = found[j];
            }
        }
        write(t);
    }

    // A leaf's spheres, eight lanes at once: drawn at all (type shown, inside the clip, radius,
    // in front of the near plane) and within the tile's slopes; the few that are go to
    // testSphere on the rows and columns they may cover.
    // What taking `e` will read, asked of memory now: the children are taken in a few steps,
    // and a large set's nodes and particles are rarely in cache (10^8 spheres: 1 GB).
    void prefetch(const StackEntry& e) const {
        if (SphereTree::leafCount(e.meta) == SphereTree::kInner) {
            const char* node = reinterpret_cast<const char*>(&f.tree.nodes()[e.child]);
            for (int line = 0; line < 4; ++line) __builtin_prefetch(node + 64 * line);
        } else if (f.quantized) {
            __builtin_prefetch(&f.set.quantized.offsets[e.child]);
            __builtin_prefetch(&f.set.quantized.boxes[SphereTree::leafBlock(e.meta)]);
        } else {
            __builtin_prefetch(&f.set.positions[e.child]);
            __builtin_prefetch(reinterpret_cast<const char*>(&f.set.positions[e.child]) + 64);
        }
    }

    void castLeaf(Tile& t, std::uint32_t first, std::uint32_t meta) {
        ++stats.leaves;
        const data::ParticleSet& set = f.set;
        const view::ViewParams& v = f.v;
        const std::uint32_t count = SphereTree::leafCount(meta);
        const data::QuantBox* lattice = f.quantized ? &set.quantized.boxes[SphereTree::leafBlock(meta)] : nullptr;
        alignas(32) float px[8] = {}, py[8] = {}, pz[8] = {}, pr[8] = {};
        int live = 0;
        for (std::uint32_t k = 0; k < count; ++k) {
            const std::uint32_t i = first + k;
            const std::uint32_t type = set.typeIds.empty() ? 0u : set.typeIds[i];
            if ((f.hidden[type >> 5] >> (type & 31u)) & 1u) continue;
            const float r = set.radii.empty() ? f.typeRadius[type] : set.radii[i] * f.look.radiusScale;
            const glm::vec3 p = lattice ? lattice->decode(set.quantized.offsets[i]) : set.positions[i];
            bool clipped = false;
            for (int c = 0; c < v.clipCount; ++c) {  // common.glsl glyphClipped
                const glm::vec4& plane = v.clipScene[static_cast<std::size_t>(c)];
                const float reach = v.clipCap ? r : 0.0f;
                clipped = clipped || plane.x * p.x + plane.y * p.y + plane.z * p.z > plane.w + reach;
            }
            if (clipped) continue;
            px[k] = p.x;
            py[k] = p.y;
            pz[k] = p.z;
            pr[k] = r;
            live |= 1 << k;
        }
        if (!live) return;
        // As common.glsl's toView: R ((p - eyeHigh) - eyeLow).
        const glm::mat3& m = v.viewRotation;
        const F8 x = (load(px) - splat(v.eyeHigh.x)) - splat(v.eyeLow.x), y = (load(py) - splat(v.eyeHigh.y)) - splat(v.eyeLow.y),
                 z = (load(pz) - splat(v.eyeHigh.z)) - splat(v.eyeLow.z);
        const F8 cx = fmadd(splat(m[0][0]), x, fmadd(splat(m[1][0]), y, splat(m[2][0]) * z));
        const F8 cy = fmadd(splat(m[0][1]), x, fmadd(splat(m[1][1]), y, splat(m[2][1]) * z));
        const F8 cz = fmadd(splat(m[0][2]), x, fmadd(splat(m[1][2]), y, splat(m[2][2]) * z));
        const F8 r = load(pr), zero = splat(0.0f), nearW = splat(v.nearPlane);
        const F8 w = zero - cz;
        M8 drawn = laneMask(live) & (r > zero) & (w + r > nearW);
        const M8 crossing = w - r <= nearW;  // the near plane cuts it: every pixel of the tile is a candidate
        // The slopes (u / w) it spans, conservative from its box (no tangents), against the tile's.
        const F8 inNear = splat(1.0f) / (w - r), inFar = splat(1.0f) / (w + r);
        const F8 xl = cx - r, xh = cx + r, yl = cy - r, yh = cy + r;
        const F8 sxl = xl * select(xl < zero, inNear, inFar), sxh = xh * select(xh > zero, inNear, inFar);
        const F8 syl = yl * select(yl < zero, inNear, inFar), syh = yh * select(yh > zero, inNear, inFar);
        auto widened = [zero](F8 s, float sign) { return fmadd(splat(sign * kSlack), splat(1.0f) + max(s, zero - s), s); };
        const M8 overlaps = (widened(sxh, 1.0f) >= splat(t.slopeX[0])) & (widened(sxl, -1.0f) <= splat(t.slopeX[t.cols - 1])) &
                            (widened(syh, 1.0f) >= splat(t.slopeY[0])) & (widened(syl, -1.0f) <= splat(t.slopeY[t.rows - 1]));
        int candidates = bits(drawn & (crossing | overlaps));
        if (!candidates) return;
        alignas(32) float vx[8], vy[8], vz[8], lx[8], hx[8], ly[8], hy[8];
        store(vx, cx);
        store(vy, cy);
        store(vz, cz);
        store(lx, widened(sxl, -1.0f));
        store(hx, widened(sxh, 1.0f));
        store(ly, widened(syl, -1.0f));
        store(hy, widened(syh, 1.0f));
        const int crosses = bits(crossing);
        while (candidates) {
            const int k = std::countr_zero(static_cast<unsigned>(candidates));
            candidates &= candidates - 1;
            int row0 = 0, row1 = t.rows - 1, c0 = 0, c1 = t.cols - 1;
            if (!((crosses >> k) & 1)) {
                // The pixels whose centres' slopes lie within [lo, hi]: the slope's pixel
                // coordinate, widened by a thousandth of a pixel (the ray test decides the rest).
                c0 = std::max(c0, static_cast<int>(std::ceil(fmaf(lx[k], f.toPixel.x, f.toPixel.z) - 1e-3f)) - t.x0);
                c1 = std::min(c1, static_cast<int>(std::floor(fmaf(hx[k], f.toPixel.x, f.toPixel.z) + 1e-3f)) - t.x0);
                row0 = std::max(row0, static_cast<int>(std::ceil(fmaf(ly[k], f.toPixel.y, f.toPixel.w) - 1e-3f)) - t.y0);
                row1 = std::min(row1, static_cast<int>(std::floor(fmaf(hy[k], f.toPixel.y, f.toPixel.w) + 1e-3f)) - t.y0);
                if (c0 > c1 || row0 > row1) continue;
            }
            ++stats.spheres;
            const int lanes = ((1 << (c1 + 1)) - 1) & ~((1 << c0) - 1);
            testSphere(t, glm::vec3(vx[k], vy[k], vz[k]), pr[k], first + static_cast<std::uint32_t>(k), row0, row1, laneMask(lanes));
        }
    }

    // One sphere against the tile's rows [row0, row1], lanes `cols`: glyph.frag's ray cast.
    void testSphere(Tile& t, const glm::vec3& c, float r, std::uint32_t id, int row0, int row1, M8 cols) {
        const view::ViewParams& v = f.v;
        const F8 cx = splat(c.x), cy = splat(c.y), cz = splat(c.z), rr = splat(r);
        const F8 cc = splat(glm::dot(c, c) - r * r);
        const F8 nearW = splat(v.nearPlane), zero = splat(0.0f), minus = splat(-1.0f);
        const I8 ids = splatI(id);
        // Rows whose pixels all hold a hit nearer than the sphere's nearest point are passed over
        // (most of a row's rays, once a tile's first layer is in: the spheres behind it).
        const float nearest = -c.z - r;
        for (int row = row0; row <= row1; ++row) {
            if (nearest > hmax(select(cols, t.bestW[row], zero))) continue;
            const F8 dx = t.dx[row], dy = t.dy[row], dz = t.dz[row];
            const F8 b = fmadd(cx, dx, fmadd(cy, dy, cz * dz));
            const F8 lx = b * dx - cx, ly = b * dy - cy, lz = b * dz - cz;
            const F8 ll = sqrt(fmadd(lx, lx, fmadd(ly, ly, lz * lz)));
            const F8 disc = (rr - ll) * (rr + ll);
            M8 hit = cols & (disc >= zero);
            if (!any(hit)) continue;
            const F8 root = sqrt(max(disc, zero));
            const F8 q = select(b >= zero, b + root, b - root);
            const F8 t0 = select(q == zero, zero, cc / q);
            F8 tIn = min(t0, q), tOut = max(t0, q);
            F8 inPlane = minus, outPlane = minus;
            if (v.clipCap) {
                for (int k = 0; k < v.clipCount; ++k) {
                    const glm::vec4& pl = v.clipView[static_cast<std::size_t>(k)];
                    const F8 den = fmadd(splat(pl.x), dx, fmadd(splat(pl.y), dy, splat(pl.z) * dz));
                    const M8 parallel = den == zero;
                    if (pl.w < 0.0f) hit = andNot(hit, parallel);
                    const F8 at = splat(pl.w) / den;
                    const M8 enters = andNot((den < zero) & (at > tIn), parallel), leaves = andNot((den > zero) & (at < tOut), parallel);
                    tIn = select(enters, at, tIn);
                    inPlane = select(enters, splat(static_cast<float>(k)), inPlane);
                    tOut = select(leaves, at, tOut);
                    outPlane = select(leaves, splat(static_cast<float>(k)), outPlane);
                }
                hit = hit & (tIn <= tOut);
            }
            const F8 wPerT = zero - dz;
            const M8 inside = tIn * wPerT < nearW;  // the near plane cuts the sphere here: its far half's inside shows
            const F8 tHit = select(inside, tOut, tIn);
            const F8 wHit = tHit * wPerT;
            hit = hit & (wHit >= nearW);
            const M8 better = hit & ((wHit < t.bestW[row]) | ((wHit == t.bestW[row]) & lessU(ids, t.bestId[row])));
            if (!any(better)) continue;
            // The normal: the sphere's, or a cap's plane; reversed where the inside shows.
            const F8 inv = splat(1.0f / r);
            F8 nx = (fmadd(tHit, dx, zero) - cx) * inv, ny = (fmadd(tHit, dy, zero) - cy) * inv, nz = (fmadd(tHit, dz, zero) - cz) * inv;
            if (v.clipCap) {
                const F8 plane = select(inside, outPlane, inPlane);
                for (int k = 0; k < v.clipCount; ++k) {
                    const glm::vec4& pl = v.clipView[static_cast<std::size_t>(k)];
                    const M8 isK = plane == splat(static_cast<float>(k));
                    nx = select(isK, splat(pl.x), nx);
                    ny = select(isK, splat(pl.y), ny);
                    nz = select(isK, splat(pl.z), nz);
                }
            }
            const F8 facing = select(inside, minus, splat(1.0f));
            t.bestW[row] = select(better, wHit, t.bestW[row]);
            t.bestId[row] = select(better, ids, t.bestId[row]);
            t.nx[row] = select(better, nx * facing, t.nx[row]);
            t.ny[row] = select(better, ny * facing, t.ny[row]);
            t.nz[row] = select(better, nz * facing, t.nz[row]);
        }
    }

    std::uint32_t wordOf(std::uint32_t i) const {
        const data::ParticleSet& set = f.set;
        if (f.look.column) return std::bit_cast<std::uint32_t>(f.look.column[i]);
        if (!set.colours.empty()) {
            const glm::u8vec4 c = set.colours[i];
            return static_cast<std::uint32_t>(c.r) | static_cast<std::uint32_t>(c.g) << 8 | static_cast<std::uint32_t>(c.b) << 16 | static_cast<std::uint32_t>(c.a) << 24;
        }
        return f.look.typeWord[set.typeIds.empty() ? 0u : set.typeIds[i]];
    }

    static std::uint32_t packNormal(float x, float y, float z) {
        auto unorm10 = [](float c) { return static_cast<std::uint32_t>(std::lround(std::clamp(c * 0.5f + 0.5f, 0.0f, 1.0f) * 1023.0f)); };
        return unorm10(x) | unorm10(y) << 10 | unorm10(z) << 20 | 3u << 30;
    }

    void write(const Tile& t) {
        view::GBufferLayers& out = f.out;
        const float nearPlane = f.v.nearPlane;
        for (int r = 0; r < t.rows; ++r) {
            alignas(32) float w[8], nx[8], ny[8], nz[8], dx[8], dy[8], dz[8];
            alignas(32) std::uint32_t id[8];
            store(w, t.bestW[r]);
            storeI(id, t.bestId[r]);
            store(nx, t.nx[r]);
            store(ny, t.ny[r]);
            store(nz, t.nz[r]);
            store(dx, t.dx[r]);
            store(dy, t.dy[r]);
            store(dz, t.dz[r]);
            const std::size_t row = static_cast<std::size_t>(t.y0 + r) * static_cast<std::size_t>(f.width) + static_cast<std::size_t>(t.x0);
            std::uint8_t* rgba = f.shade ? f.image->rgba.data() + 4 * (static_cast<std::size_t>(f.height - 1 - t.y0 - r) * static_cast<std::size_t>(f.width) +
                                                                        static_cast<std::size_t>(t.x0))
                                         : nullptr;  // the image's rows run top-down
            for (int k = 0; k < t.cols; ++k) {
                const std::size_t at = row + static_cast<std::size_t>(k);
                if (id[k] == kNoHit) {
                    out.depth[at] = 0.0f;
                    out.ids[at] = out.words[at] = out.nDotV[at] = 0;
                    if (f.normals) out.normals[at] = 0;
                    if (rgba) shadePixel(0, 0, 0.0f, *f.shade, rgba + 4 * k);
                    continue;
                }
                ++stats.hitPixels;
                out.depth[at] = nearPlane / w[k];
                out.ids[at] = id[k] + 1;
                const std::uint32_t word = wordOf(id[k]);
                out.words[at] = word;
                const float nDotV = std::clamp(-(nx[k] * dx[k] + ny[k] * dy[k] + nz[k] * dz[k]), 0.0f, 1.0f);
                out.nDotV[at] = std::bit_cast<std::uint32_t>(nDotV);
                if (f.normals) out.normals[at] = packNormal(nx[k], ny[k], nz[k]);
                if (rgba) shadePixel(id[k] + 1, word, nDotV, *f.shade, rgba + 4 * k);
            }
        }
    }
};

} // namespace

RayCaster::RayCaster(unsigned threads) { setThreads(threads); }

void RayCaster::setThreads(unsigned threads) {
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    threads_ = std::min(threads, 256u);
}

CastStats RayCaster::cast(const SphereTree& tree, const data::ParticleSet& set, const CastLook& look, const view::ViewParams& v, bool normals,
                          view::GBufferLayers& out, const ShadeSettings* shade, view::Image* image) const {
    const auto start = std::chrono::steady_clock::now();
    const int width = v.viewport.x, height = v.viewport.y;
    const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    out.width = width;
    out.height = height;
    out.words.resize(pixels);
    out.nDotV.resize(pixels);
    out.ids.resize(pixels);
    out.depth.resize(pixels);
    out.normals.resize(normals ? pixels : 0);
    CastStats total;
    if (tree.empty()) {
        std::fill(out.words.begin(), out.words.end(), 0u);
        std::fill(out.nDotV.begin(), out.nDotV.end(), 0u);
        std::fill(out.ids.begin(), out.ids.end(), 0u);
        std::fill(out.depth.begin(), out.depth.end(), 0.0f);
        std::fill(out.normals.begin(), out.normals.end(), 0u);
        total.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        return total;
    }
    if (shade) {
        image->width = width;
        image->height = height;
        image->rgba.resize(pixels * 4);
        image->viewDepth.clear();
    }
    Frame f{tree, set, look, v, normals, out, shade, image, width, height, (width + kTile - 1) / kTile, (height + kTile - 1) / kTile, {}, {}, 4e-6f, 0.0f,
            set.isQuantized(), glm::vec4(0.0f), look.typeRadius.data(), look.hiddenTypes.data()};
    // slope = ((x + 0.5) / W * 2 - 1) / projScale, so x = (slope projScale + 1) W / 2 - 0.5.
    f.toPixel = glm::vec4(v.projScale.x * 0.5f * static_cast<float>(width), v.projScale.y * 0.5f * static_cast<float>(height), 0.5f * static_cast<float>(width) - 0.5f,
                          0.5f * static_cast<float>(height) - 0.5f);
    for (int a = 0; a < 3; ++a) f.axis[a] = glm::vec3(v.viewRotation[0][a], v.viewRotation[1][a], v.viewRotation[2][a]);
    f.eye = glm::dvec3(v.eyeHigh) + glm::dvec3(v.eyeLow);
    glm::vec3 lo(kInf), hi(-kInf);
    for (const SphereTree::Node& n = tree.nodes()[tree.root()]; const unsigned k : {0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u})
        for (int a = 0; a < 3; ++a)
            if (n.lo[a][k] <= n.hi[a][k]) {
                lo[a] = std::min(lo[a], n.lo[a][k]);
                hi[a] = std::max(hi[a], n.hi[a][k]);
            }
    for (int a = 0; a < 3; ++a) f.sceneScale = std::max({f.sceneScale, std::abs(lo[a]), std::abs(hi[a])});
    f.sceneScale += look.boxGrow;
    const std::vector<std::uint32_t> order = mortonTileOrder(f.tilesX, f.tilesY);
    std::vector<std::unique_ptr<Worker>> workers(std::min<std::size_t>(threads_, order.size()));
    for (auto& w : workers) w = std::make_unique<Worker>(Worker{f, {}, {}});
    parallelFor(order.size(), threads_, [&](std::size_t i, unsigned thread) {
        const int tile = static_cast<int>(order[i]);
        workers[thread]->castTile(tile % f.tilesX, tile / f.tilesX);
    });
    for (const auto& w : workers) {
        const CastStats& s = w->stats;
        total.tiles += s.tiles;
        total.nodes += s.nodes;
        total.leaves += s.leaves;
        total.spheres += s.spheres;
        total.hitPixels += s.hitPixels;
    }
    total.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return total;
}

} // namespace glyphcast::cpu
