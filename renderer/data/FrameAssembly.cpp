#include "renderer/data/FrameAssembly.h"

#include <algorithm>
#include <cmath>

namespace glyphcast::data {

AssembledFrame assembleFrame(const AtomColumns& c) {
    AssembledFrame out;
    ParticleSet& set = out.set;
    const std::size_t n = c.atoms;
    auto at = [&](std::size_t i) { return glm::dvec3(c.xyz[3 * i], c.xyz[3 * i + 1], c.xyz[3 * i + 2]) * c.scale; };
    for (std::size_t i = 0; i < n; ++i) {
        const glm::dvec3 p = at(i);
        if (!fitsFloat(p)) continue;
        if (std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) > 1e3) set.origin = glm::round(p);
        break;
    }
    set.positions.resize(n);
    if (c.types) set.typeIds.resize(n);
    bool keys = c.keepKeys;
    if (keys) set.keys.resize(n);
    if (c.values) {
        set.attribute = ParticleAttribute::accumulating(c.valueName);
        set.attribute->values.resize(n);
    }
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const glm::dvec3 p = at(i);
        if (!fitsFloat(p)) {
            ++set.skippedNonFinite;
            continue;
        }
        set.positions[kept] = glm::vec3(p - set.origin);
        if (c.types) {
            set.typeIds[kept] = static_cast<std::uint8_t>(c.types[i]);
            out.typeCount = std::max(out.typeCount, static_cast<std::size_t>(c.types[i]) + 1);
        }
        if (keys) {
            const long long id = c.ids ? c.ids[i] : static_cast<long long>(i);
            if (id < 0 || id > 0xfffffffell) keys = false;
            else set.keys[kept] = static_cast<std::uint32_t>(id);
        }
        if (c.values) {
            const float v = c.values[i];
            set.attribute->values[kept] = v;
            if (std::isfinite(v)) {
                set.attribute->min = std::min(set.attribute->min, v);
                set.attribute->max = std::max(set.attribute->max, v);
            }
        }
        ++kept;
    }
    set.truncateParticles(kept);
    if (!keys) set.keys = {};
    set.keysAreIds = keys && c.ids;
    if (set.attribute) set.attribute->finishRange();
    return out;
}

void finishTypedFrame(ParticleSet& set, std::size_t typeCount, bool oneBasedNames, const std::string& prefix, float radius,
                      const std::optional<float>& radiusOverride) {
    set.types.clear();
    for (std::size_t t = 0; t < typeCount; ++t)
        set.types.push_back(ParticleType{prefix + " " + std::to_string(oneBasedNames ? t + 1 : t), radiusOverride.value_or(radius), categoricalColour(t)});
    set.compactTypes();
    set.checkInvariants();
}

} // namespace glyphcast::data
