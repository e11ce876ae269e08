#include "renderer/data/Quantize.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace glyphcast::data {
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

QuantBox quantizeRun(const ParticleSet& set, std::size_t first, std::size_t last, glm::u16vec3* offsets, QuantizeReport& report, glm::vec3& movedLo,
                     glm::vec3& movedHi) {
    glm::vec3 lo = set.positions[first], hi = lo;
    for (std::size_t i = first; i < last; ++i) {
        lo = glm::min(lo, set.positions[i]);
        hi = glm::max(hi, set.positions[i]);
    }
    const QuantBox box = latticeFor(lo, hi);
    movedLo = glm::vec3(std::numeric_limits<float>::max());
    movedHi = glm::vec3(std::numeric_limits<float>::lowest());
    // Steps are powers of two: multiplying by the inverse is the division, exactly.
    const glm::dvec3 inverse = 1.0 / glm::dvec3(box.step), base(box.lo);
    double worst = 0, worstInRadii = 0;  // squared
    for (std::size_t i = first; i < last; ++i) {
        const glm::vec3 p = set.positions[i];
        const glm::dvec3 t = glm::clamp(glm::round((glm::dvec3(p) - base) * inverse), glm::dvec3(0.0), glm::dvec3(kLevels));
        const glm::u16vec3 o(t);
        const glm::vec3 moved = box.decode(o);
        const glm::dvec3 d = glm::dvec3(moved) - glm::dvec3(p);
        const double d2 = glm::dot(d, d);
        worst = std::max(worst, d2);
        const double r = set.radiusOf(i);
        if (r > 0) worstInRadii = std::max(worstInRadii, d2 / (r * r));
        offsets[i] = o;
        movedLo = glm::min(movedLo, moved);
        movedHi = glm::max(movedHi, moved);
    }
    report.largestError = std::max(report.largestError, std::sqrt(worst));
    report.largestErrorInRadii = std::max(report.largestErrorInRadii, std::sqrt(worstInRadii));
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
            glm::vec3 movedLo, movedHi;
            q.boxes.push_back(quantizeRun(set, b, e, q.offsets.data(), report, movedLo, movedHi));
            q.firstOfBox.push_back(static_cast<std::uint32_t>(b));
        }
    }
    for (std::size_t b = 0; b < q.boxes.size(); ++b) {  // the moved centres, for the boxes
        const std::size_t end = b + 1 < q.boxes.size() ? q.firstOfBox[b + 1] : q.offsets.size();
        for (std::size_t i = q.firstOfBox[b]; i < end; ++i) set.positions[i] = q.boxes[b].decode(q.offsets[i]);
    }
    grid.refit(set);  // the boxes now hold the moved centres' spheres
    set.positions = {};  // frees the float array
    set.quantized = std::move(q);
    set.checkInvariants();
    return report;
}

} // namespace glyphcast::data