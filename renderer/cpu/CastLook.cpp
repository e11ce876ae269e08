#include "renderer/cpu/CastLook.h"

#include "renderer/data/Elements.h"

#include <algorithm>

namespace glyphcast::cpu {

CastLook makeCastLook(const data::ParticleSet& set, const protocol::TypeLook& look, const std::array<std::uint32_t, 8>& hiddenTypes, float maxRadius, const float* column) {
    CastLook c;
    c.hiddenTypes = hiddenTypes;
    c.column = column;
    const std::vector<data::ParticleType> types = look.plain() ? set.types : data::restyledTypes(set.types, look);
    float grow = 0.0f;
    for (std::size_t t = 0; t < types.size() && t < c.typeRadius.size(); ++t) {
        c.typeRadius[t] = types[t].radius;
        const glm::u8vec4 rgb = types[t].colour;
        c.typeWord[t] = static_cast<std::uint32_t>(rgb.r) | static_cast<std::uint32_t>(rgb.g) << 8 | static_cast<std::uint32_t>(rgb.b) << 16 | 0xffu << 24;
        grow = std::max(grow, types[t].radius - set.types[t].radius);
    }
    c.radiusScale = static_cast<float>(look.radiusScale);
    if (!set.radii.empty()) grow = std::max(grow, static_cast<float>((look.radiusScale - 1.0) * maxRadius));
    // A hair more than the growth: the boxes are floats.
    c.boxGrow = grow > 0.0f ? grow * 1.0001f + 1e-6f * maxRadius : 0.0f;
    return c;
}

} // namespace glyphcast::cpu
