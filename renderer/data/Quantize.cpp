#include "renderer/data/Quantize.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace glyphcast {
namespace {

constexpr double kLevels = 65535.0;

// The smallest power of two at least x (x > 0).
double powerOfTwoAtLeast(double x) {
    int e = 0;
    const double m = std::frexp(x, &e);  // x = m 2^e, m in [0.5, 1)
    return std::ldexp(1.0, m == 0.5 ? e - 1 : e);
}

// The spacing of floats at magnitude m (m >= 0): ulp of the largest float <= m.
double floatSpacingAt(double m) {
    if (!(m > 0)) return 0.0;
    int e = 0;
    std::frexp(m, &e);  // m = f 2^e, f in [0.5, 1): floats there are 2^(e - 24) apart
    return std::ldexp(1.0, e - 24);
}

} // namespace

std::string_view positionStorageName(PositionStorage s) { return s == PositionStorage::Float ? "float" : "16bit"; }

std::optional<PositionStorage> parsePositionStorage(std::string_view name) {
    if (name == "float") return PositionStorage::Float;
    if (name == "16bit") return PositionStorage::Quantized16;
    return std::nullopt;
}

QuantBox latticeFor(glm::vec3 lo, glm::vec3 hi) {
    QuantBox box;
    for (int a = 0; a < 3; ++a) {
        const double l = lo[a], h = std::max(hi[a], lo[a]);
        const double magnitude = std::max(std::abs(l), std::abs(h));
        // 65534 steps for the range, so that rounding lo down still leaves hi within 65535;
        // and no finer than floats there, so that |lattice point| / step stays at most 2^24
        // (every such multiple of a power of two is a float).
        const double step = powerOfTwoAtLeast(std::max({(h - l) / (kLevels - 1.0), floatSpacingAt(magnitude), 0x1p-100}));
        box.step[a] = static_cast<float>(step);
        box.lo[a] = static_cast<float>(std::floor(l / step) * step);
    }
    return box;
}

QuantizeReport quantizePositions(ParticleSet& set, CellGrid& grid) {
    set.checkInvariants();
    if (set.isQuantized()) {
        std::fprintf(stderr, "glyphcast: quantizePositions on a set already quantized\n");
        std::abort();
    }
    QuantizeReport report;
    QuantizedPositions q;
    q.offsets.resize(set.positions.size());
    q.boxes.reserve(grid.blocks().size());
    q.firstOfBox.reserve(grid.blocks().size());
    for (const GridCell& cell : grid.cells()) {
        for (std::uint64_t b = cell.begin; b < cell.begin + cell.count; b += kBlockParticles) {
            const std::uint64_t e = std::min(cell.begin + cell.count, b + kBlockParticles);
            glm::vec3 lo = set.positions[b], hi = lo;
            for (std::uint64_t i = b; i < e; ++i) {
                lo = glm::min(lo, set.positions[i]);
                hi = glm::max(hi, set.positions[i]);
            }
            const QuantBox box = latticeFor(lo, hi);
            for (std::uint64_t i = b; i < e; ++i) {
                const glm::vec3 p = set.positions[i];
                glm::u16vec3 o;
                for (int a = 0; a < 3; ++a) {
                    const double t = std::nearbyint((static_cast<double>(p[a]) - box.lo[a]) / box.step[a]);
                    o[a] = static_cast<std::uint16_t>(std::clamp(t, 0.0, kLevels));
                }
                const glm::vec3 moved = box.decode(o);
                const double d = glm::length(glm::dvec3(moved) - glm::dvec3(p));
                report.largestError = std::max(report.largestError, d);
                const double r = set.radiusOf(static_cast<std::size_t>(i));
                if (r > 0) report.largestErrorInRadii = std::max(report.largestErrorInRadii, d / r);
                q.offsets[i] = o;
                set.positions[i] = moved;
            }
            q.boxes.push_back(box);
            q.firstOfBox.push_back(static_cast<std::uint32_t>(b));
        }
    }
    grid.refit(set);  // the boxes now hold the moved centres' spheres
    set.positions = {};  // frees the float array
    set.quantized = std::move(q);
    set.checkInvariants();
    return report;
}

} // namespace glyphcast
