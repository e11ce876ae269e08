#include "renderer/data/Synthetic.h"

#include "renderer/data/DataError.h"

#include <algorithm>
#include <cmath>
#include <functional>

namespace glyphcast::data {
namespace {

constexpr double kPi = 3.14159265358979323846;

// splitmix64: a fast, well-mixed generator; enough for jitter and sampling.
struct Rng {
    std::uint64_t state;
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

// The fcc basis in units of the lattice constant.
constexpr float kBasis[4][3] = {{0.f, 0.f, 0.f}, {0.5f, 0.5f, 0.f}, {0.5f, 0.f, 0.5f}, {0.f, 0.5f, 0.5f}};

struct Lattice {
    int nx = 0, ny = 0, nz = 0;  // unit cells per axis
    std::uint64_t sites() const { return 4ull * static_cast<std::uint64_t>(nx) * ny * nz; }
};

// Visits every lattice site (un-jittered position) in a fixed order.
template <class Fn>
void forEachSite(const Lattice& l, Fn&& fn) {
    const float a = kAluminiumLattice;
    for (int k = 0; k < l.nz; ++k)
        for (int j = 0; j < l.ny; ++j)
            for (int i = 0; i < l.nx; ++i)
                for (const auto& b : kBasis)
                    fn(glm::vec3((static_cast<float>(i) + b[0]) * a, (static_cast<float>(j) + b[1]) * a,
                                 (static_cast<float>(k) + b[2]) * a));
}

// Picks exactly `want` of the lattice sites that `keep` accepts, uniformly (selection
// sampling, Knuth's Algorithm S), jitters them and appends them to `out`.
void sampleLattice(const Lattice& l, const std::function<bool(const glm::vec3&)>& keep, std::uint64_t available,
                   std::uint64_t want, Rng& rng, ParticleArray<glm::vec3>& out) {
    std::uint64_t seen = 0, taken = 0;
    const float jitter = 0.04f * kAluminiumLattice;
    forEachSite(l, [&](const glm::vec3& p) {
        if (taken == want || !keep(p)) return;
        const std::uint64_t left = available - seen++;
        if (static_cast<double>(left) * rng.uniform() >= static_cast<double>(want - taken)) return;
        ++taken;
        const std::uint64_t bits = rng.next();
        auto unit = [](std::uint64_t v) { return static_cast<float>(v & 0x1fffff) * (2.0f / 0x1fffff) - 1.0f; };
        out.push_back(p + jitter * glm::vec3(unit(bits), unit(bits >> 21), unit(bits >> 42)));
    });
}

std::uint64_t countSites(const Lattice& l, const std::function<bool(const glm::vec3&)>& keep) {
    std::uint64_t n = 0;
    forEachSite(l, [&](const glm::vec3& p) { n += keep(p) ? 1 : 0; });
    return n;
}

ParticleSet crack(const SyntheticParams& params, Rng& rng) {
    const double aspect = std::clamp(params.aspect, 0.1, 1000.0);
    // Slab of aspect : 1 : 0.5 unit cells; a wedge crack at mid-width from the top face down to
    // 45% of the height, 10% of the height wide at the top. About 2.75% / aspect is removed.
    const double cells = static_cast<double>(params.count) / 4.0 / (1.0 - 0.0275 / aspect) * 1.01;
    int ny = std::max(2, static_cast<int>(std::ceil(std::cbrt(2.0 * cells / aspect))));
    for (;;) {
        Lattice l{std::max(2, static_cast<int>(std::lround(aspect * ny))), ny, std::max(1, ny / 2)};
        const float a = kAluminiumLattice;
        const float width = static_cast<float>(l.nx) * a, height = static_cast<float>(l.ny) * a;
        const float tipY = 0.45f * height, mouth = 0.05f * height, centreX = 0.5f * width;
        auto keep = [=](const glm::vec3& p) {
            if (p.y <= tipY) return true;
            const float half = mouth * (p.y - tipY) / (height - tipY);
            return std::abs(p.x - centreX) > half;
        };
        const std::uint64_t available = countSites(l, keep);
        if (available < params.count) {
            ++ny;
            continue;
        }
        ParticleSet set;
        set.positions.reserve(params.count);
        sampleLattice(l, keep, available, params.count, rng, set.positions);
        set.types = {ParticleType{"Al", kAluminiumRadius, {191, 166, 166, 255}}};
        return set;
    }
}

ParticleSet ablation(const SyntheticParams& params, Rng& rng) {
    // A slab 2 : 1 : 2 (y up) with a crater of radius 0.35 * width centred on its top face, and
    // 10% of the atoms in a plume that expands upwards from the crater.
    const std::uint64_t plumeCount = params.count / 10;
    const std::uint64_t crystalCount = params.count - plumeCount;
    const double craterFraction = (2.0 / 3.0 * kPi * std::pow(0.35 * 2.0, 3)) / (2.0 * 1.0 * 2.0) * 0.5;
    const double cells = static_cast<double>(crystalCount) / 4.0 / (1.0 - craterFraction) * 1.01;
    int ny = std::max(2, static_cast<int>(std::ceil(std::cbrt(cells / 4.0))));
    ParticleSet set;
    for (;;) {
        Lattice l{2 * ny, ny, 2 * ny};
        const float a = kAluminiumLattice;
        const glm::vec3 top(static_cast<float>(l.nx) * a * 0.5f, static_cast<float>(l.ny) * a,
                            static_cast<float>(l.nz) * a * 0.5f);
        const float craterR = 0.35f * static_cast<float>(l.nx) * a * 0.5f;
        auto keep = [=](const glm::vec3& p) {
            const glm::vec3 d = p - top;
            return d.x * d.x + d.y * d.y + d.z * d.z > craterR * craterR;
        };
        const std::uint64_t available = countSites(l, keep);
        if (available < crystalCount) {
            ++ny;
            continue;
        }
        set.positions.reserve(params.count);
        sampleLattice(l, keep, available, crystalCount, rng, set.positions);
        // Plume: distance from the crater centre beyond its rim with an exponential tail cut at
        // 5 crater radii, directions in the upper hemisphere concentrated towards the vertical.
        for (std::uint64_t i = 0; i < plumeCount; ++i) {
            const double r = craterR * (1.0 + std::min(4.0, 0.8 * -std::log(1.0 - rng.uniform())));
            const double cosTheta = std::pow(rng.uniform(), 0.5);
            const double sinTheta = std::sqrt(1.0 - cosTheta * cosTheta);
            const double phi = 2.0 * kPi * rng.uniform();
            set.positions.emplace_back(top + glm::vec3(static_cast<float>(r * sinTheta * std::cos(phi)),
                                                       static_cast<float>(r * cosTheta),
                                                       static_cast<float>(r * sinTheta * std::sin(phi))));
        }
        break;
    }
    set.typeIds.assign(params.count, 0);
    std::fill(set.typeIds.begin() + static_cast<std::ptrdiff_t>(crystalCount), set.typeIds.end(), std::uint8_t{1});
    set.types = {ParticleType{"crystal", kAluminiumRadius, {191, 166, 166, 255}},
                 ParticleType{"plume", kAluminiumRadius, {242, 142, 43, 255}}};
    set.compactTypes();
    return set;
}

ParticleSet randomCloud(const SyntheticParams& params, Rng& rng) {
    // fcc density: 4 atoms per a^3.
    const double side = std::cbrt(static_cast<double>(params.count) / 4.0) * kAluminiumLattice;
    ParticleSet set;
    set.positions.resize(params.count);
    set.typeIds.resize(params.count);
    for (std::uint64_t i = 0; i < params.count; ++i) {
        const std::uint64_t bits = rng.next();
        auto unit = [](std::uint64_t v) { return static_cast<double>(v & 0x1fffff) * (1.0 / 0x200000); };
        set.positions[i] = glm::vec3(glm::dvec3(unit(bits), unit(bits >> 21), unit(bits >> 42)) * side);
        set.typeIds[i] = static_cast<std::uint8_t>(bits >> 62);
    }
    set.types.clear();
    for (int t = 0; t < 4; ++t)
        set.types.push_back(ParticleType{"type" + std::to_string(t + 1), kAluminiumRadius, categoricalColour(static_cast<std::size_t>(t))});
    set.compactTypes();
    return set;
}

ParticleSet fccBlock(const SyntheticParams& params, Rng& rng) {
    // The first n sites of an m^3-cell cube, x slowest, z fastest, four basis atoms a cell (the
    // order of the ParaView peer's generator), each moved by a gaussian of sigma 0.05.
    std::uint64_t m = static_cast<std::uint64_t>(std::ceil(std::cbrt(static_cast<double>(params.count) / 4.0)));
    while (4 * m * m * m < params.count) ++m;
    ParticleSet set;
    set.positions.resize(params.count);
    auto gaussian = [&rng]() {
        const double u = 1.0 - rng.uniform(), v = rng.uniform();
        return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * kPi * v);
    };
    std::uint64_t n = 0;
    for (std::uint64_t i = 0; i < m && n < params.count; ++i)
        for (std::uint64_t j = 0; j < m && n < params.count; ++j)
            for (std::uint64_t k = 0; k < m && n < params.count; ++k)
                for (const auto& b : kBasis) {
                    if (n == params.count) break;
                    const glm::dvec3 site(static_cast<double>(i) + b[0], static_cast<double>(j) + b[1], static_cast<double>(k) + b[2]);
                    set.positions[n++] = glm::vec3(site + kFccJitter * glm::dvec3(gaussian(), gaussian(), gaussian()));
                }
    set.types = {ParticleType{"atom", kFccTouchingRadius, {217, 140, 64, 255}}};
    return set;
}

ParticleSet denseLiquid(const SyntheticParams& params, Rng& rng) {
    // A cube at a molecular liquid's atom density (water's, 0.1 atoms per A^3: sites 2.15 A
    // apart), each site moved by a gaussian of sigma 0.35 spacings so that no order is left, the
    // atoms drawn as O, H, C and N (30, 50, 10, 10%) at their van der Waals radii, each radius
    // spread by +-10%: overlapping spheres of four sizes, as a urea-water mixture looks.
    constexpr double kSpacing = 2.15, kJitter = 0.35;
    std::uint64_t m = static_cast<std::uint64_t>(std::ceil(std::cbrt(static_cast<double>(params.count))));
    while (m * m * m < params.count) ++m;
    auto gaussian = [&rng]() {
        const double u = 1.0 - rng.uniform(), v = rng.uniform();
        return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * kPi * v);
    };
    ParticleSet set;
    set.types = {ParticleType{"O", 1.52f, {230, 60, 50, 255}}, ParticleType{"H", 1.10f, {235, 235, 235, 255}}, ParticleType{"C", 1.70f, {90, 90, 90, 255}},
                 ParticleType{"N", 1.55f, {60, 90, 230, 255}}};
    set.positions.resize(params.count);
    set.typeIds.resize(params.count);
    set.radii.resize(params.count);
    std::uint64_t n = 0;
    for (std::uint64_t i = 0; i < m && n < params.count; ++i)
        for (std::uint64_t j = 0; j < m && n < params.count; ++j)
            for (std::uint64_t k = 0; k < m && n < params.count; ++k, ++n) {
                const glm::dvec3 site(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
                set.positions[n] = glm::vec3((site + kJitter * glm::dvec3(gaussian(), gaussian(), gaussian())) * kSpacing);
                const double pick = rng.uniform();
                const std::uint8_t t = pick < 0.3 ? 0 : pick < 0.8 ? 1 : pick < 0.9 ? 2 : 3;
                set.typeIds[n] = t;
                set.radii[n] = static_cast<float>(set.types[t].radius * (0.9 + 0.2 * rng.uniform()));
            }
    set.compactTypes();
    return set;
}

} // namespace

bool isSyntheticKind(const std::string& kind) {
    return kind == "crack" || kind == "ablation" || kind == "random" || kind == "fcc" || kind == "liquid";
}

ParticleSet generateSynthetic(const SyntheticParams& params) {
    const std::string source = "synthetic:" + params.kind;
    constexpr std::uint64_t kMaxCount = 4'000'000'000ull;
    if (params.count == 0) throw DataError(source, "", "n must be at least 1");
    if (params.count > kMaxCount) throw DataError(source, "", "n must be at most 4e9");
    Rng rng{params.seed * 0x2545f4914f6cdd1dull + 0x1234567ull};
    ParticleSet set;
    if (params.kind == "crack") set = crack(params, rng);
    else if (params.kind == "ablation") set = ablation(params, rng);
    else if (params.kind == "random") set = randomCloud(params, rng);
    else if (params.kind == "fcc") set = fccBlock(params, rng);
    else if (params.kind == "liquid") set = denseLiquid(params, rng);
    else throw DataError(source, "", kUnknownSyntheticKind);
    set.checkInvariants();
    return set;
}

} // namespace glyphcast::data