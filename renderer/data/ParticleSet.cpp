#include "renderer/data/ParticleSet.h"

#include <algorithm>
#include <cstring>
#include <array>
#include <cmath>
#include <limits>
#include <cstdio>
#include <cstdlib>

namespace glyphcast::data {

ParticleAttribute ParticleAttribute::accumulating(std::string name, std::size_t reserve) {
    ParticleAttribute a;
    a.name = std::move(name);
    a.values.reserve(reserve);
    a.min = std::numeric_limits<float>::max();
    a.max = std::numeric_limits<float>::lowest();
    return a;
}

void ParticleAttribute::append(float v) {
    values.push_back(v);
    if (std::isfinite(v)) {
        min = std::min(min, v);
        max = std::max(max, v);
    }
}

void ParticleAttribute::finishRange() {
    if (min > max) min = max = 0.0f;
}

float ParticleSet::maxRadius() const {
    float r = 0.0f;
    if (!radii.empty()) {
        for (float v : radii) r = std::max(r, v);
        return r;
    }
    for (const ParticleType& t : types) r = std::max(r, t.radius);
    return r;
}

float ParticleSet::typicalRadius() const {
    const std::size_t n = std::min<std::size_t>(size(), 4096);
    if (n == 0) return types.empty() ? 1.0f : types[0].radius;
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) sum += radiusOf(i);
    return static_cast<float>(sum / static_cast<double>(n));
}

protocol::Box3 ParticleSet::centreBounds() const {
    const protocol::Box3 b = localCentreBounds();
    return b.empty() ? b : protocol::Box3{b.lo + origin, b.hi + origin};
}

protocol::Box3 ParticleSet::sphereBounds() const {
    const protocol::Box3 b = localSphereBounds();
    return b.empty() ? b : protocol::Box3{b.lo + origin, b.hi + origin};
}

protocol::Box3 ParticleSet::localCentreBounds() const {
    // Float accumulation per axis is exact for min/max; widen once at the end.
    if (size() == 0) return {};
    glm::vec3 lo = positionOf(0), hi = lo;
    forEachPosition([&](std::size_t, const glm::vec3& p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    });
    return protocol::Box3{glm::dvec3(lo), glm::dvec3(hi)};
}

protocol::Box3 ParticleSet::localSphereBounds() const {
    if (size() == 0) return {};
    if (radii.empty()) return localCentreBounds().inflated(maxRadius());
    protocol::Box3 box;
    forEachPosition([&](std::size_t i, const glm::vec3& position) {
        const glm::dvec3 p(position);
        box.extend(p - glm::dvec3(radii[i]));
        box.extend(p + glm::dvec3(radii[i]));
    });
    return box;
}

std::size_t ParticleSet::hostBytes() const {
    std::size_t bytes = positions.size() * sizeof(glm::vec3) + typeIds.size() * sizeof(std::uint8_t) +
                        radii.size() * sizeof(float) + colours.size() * sizeof(glm::u8vec4) + keys.size() * sizeof(std::uint32_t);
    bytes += quantized.offsets.size() * sizeof(glm::u16vec3) + quantized.boxes.size() * (sizeof(QuantBox) + sizeof(std::uint32_t));
    if (attribute) bytes += attribute->values.size() * sizeof(float);
    return bytes;
}

double ParticleSet::bytesPerParticle() const {
    return size() == 0 ? 0.0 : static_cast<double>(hostBytes()) / static_cast<double>(size());
}

void ParticleSet::dropNonFinite() {
    if (isQuantized()) {
        // Lattice positions are finite; only own radii can be bad, and removing particles would
        // shift the runs. Quantizing happens after the drop (Scene), so this is a caller bug.
        std::fprintf(stderr, "glyphcast: dropNonFinite on a quantized set\n");
        std::abort();
    }
    auto bad = [&](std::size_t i) {
        const glm::vec3& p = positions[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return true;
        return !radii.empty() && !(std::isfinite(radii[i]) && radii[i] >= 0.0f);
    };
    std::size_t kept = 0;
    const std::size_t n = positions.size();
    for (std::size_t i = 0; i < n; ++i) {
        if (bad(i)) continue;
        if (kept != i) {
            positions[kept] = positions[i];
            if (!typeIds.empty()) typeIds[kept] = typeIds[i];
            if (!radii.empty()) radii[kept] = radii[i];
            if (!colours.empty()) colours[kept] = colours[i];
            if (!keys.empty()) keys[kept] = keys[i];
            if (attribute) attribute->values[kept] = attribute->values[i];
        }
        ++kept;
    }
    if (kept == n) return;
    skippedNonFinite += n - kept;
    positions.resize(kept);
    if (!typeIds.empty()) typeIds.resize(kept);
    if (!radii.empty()) radii.resize(kept);
    if (!colours.empty()) colours.resize(kept);
    if (!keys.empty()) keys.resize(kept);
    if (attribute) attribute->values.resize(kept);
}

namespace {
template <class T>
void moveDown(ParticleArray<T>& v, std::size_t from, std::size_t to, std::size_t count) {
    if (!v.empty() && from != to && count) std::memmove(v.data() + to, v.data() + from, count * sizeof(T));
}
template <class T>
void cut(ParticleArray<T>& v, std::size_t n) {
    if (!v.empty()) v.resize(n);
}
} // namespace

void ParticleSet::moveParticles(std::size_t from, std::size_t to, std::size_t count) {
    moveDown(positions, from, to, count);
    moveDown(typeIds, from, to, count);
    moveDown(radii, from, to, count);
    moveDown(colours, from, to, count);
    moveDown(keys, from, to, count);
    if (attribute) moveDown(attribute->values, from, to, count);
}

void ParticleSet::truncateParticles(std::size_t n) {
    cut(positions, n);
    cut(typeIds, n);
    cut(radii, n);
    cut(colours, n);
    cut(keys, n);
    if (attribute) cut(attribute->values, n);
}

void ParticleSet::compactTypes() {
    std::array<std::uint8_t, 256> used{};
    for (std::uint8_t t : typeIds) used[t] = 1;
    compactTypes(used);
}

void ParticleSet::compactTypes(const std::array<std::uint8_t, 256>& used) {
    std::array<std::uint8_t, 256> remap{};
    std::vector<ParticleType> kept;
    for (std::size_t t = 0; t < types.size(); ++t) {
        if (used[t]) {
            remap[t] = static_cast<std::uint8_t>(kept.size());
            kept.push_back(types[t]);
        }
    }
    if (kept.empty()) kept.push_back(types.front());
    if (kept.size() == 1) {
        typeIds.clear();
        typeIds.shrink_to_fit();
    } else if (kept.size() != types.size()) {
        for (std::uint8_t& t : typeIds) t = remap[t];
    }
    types = std::move(kept);
}

void ParticleSet::checkInvariants() const {
    auto fail = [](const char* what) {
        std::fprintf(stderr, "glyphcast: ParticleSet invariant broken: %s\n", what);
        std::abort();
    };
    const std::size_t n = size();
    if (types.empty() || types.size() > 256) fail("types must hold 1 to 256 entries");
    if (!positions.empty() && !quantized.offsets.empty()) fail("positions both float and quantized");
    if (quantized.boxes.size() != quantized.firstOfBox.size()) fail("quantized: a first particle per box");
    if (!quantized.offsets.empty() && (quantized.boxes.empty() || quantized.firstOfBox.front() != 0)) fail("quantized: runs start at 0");
    if (!std::is_sorted(quantized.firstOfBox.begin(), quantized.firstOfBox.end())) fail("quantized: runs ascending");
    if (!typeIds.empty() && typeIds.size() != n) fail("typeIds size");
    if (!radii.empty() && radii.size() != n) fail("radii size");
    if (!colours.empty() && colours.size() != n) fail("colours size");
    if (!keys.empty() && keys.size() != n) fail("keys size");
    if (attribute && attribute->values.size() != n) fail("attribute size");
    for (std::uint8_t t : typeIds)
        if (t >= types.size()) fail("type id out of range");
}

WholeSetFacts ParticleSet::wholeFacts() const {
    WholeSetFacts w;
    // As gl::Scene takes its bounds: the centres inflated by the largest radius when the
    // particles have no radii of their own, else each sphere's.
    const protocol::Box3 centres = localCentreBounds();
    w.localBounds = radii.empty() ? (centres.empty() ? protocol::Box3{} : centres.inflated(maxRadius())) : localSphereBounds();
    w.sphereBounds = sphereBounds();
    w.typicalRadius = typicalRadius();
    w.particles = size();
    return w;
}

void keepPlacesAsKeys(ParticleSet& set) {
    if (!set.keys.empty()) return;
    set.keysAreIds = false;
    set.keys.resize(set.size());
    for (std::size_t i = 0; i < set.keys.size(); ++i) set.keys[i] = static_cast<std::uint32_t>(i);
}

glm::u8vec4 categoricalColour(std::size_t index) {
    // Tableau 10: distinct under the headlight shading and for colour-blind viewers.
    static constexpr std::array<std::uint32_t, 10> palette = {0x4e79a7, 0xf28e2b, 0xe15759, 0x76b7b2,
                                                              0x59a14f, 0xedc948, 0xb07aa1, 0xff9da7,
                                                              0x9c755f, 0xbab0ac};
    const std::uint32_t c = palette[index % palette.size()];
    return {static_cast<std::uint8_t>(c >> 16), static_cast<std::uint8_t>(c >> 8), static_cast<std::uint8_t>(c), 255};
}

} // namespace glyphcast::data