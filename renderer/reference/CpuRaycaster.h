#pragma once

#include "protocol/Camera.h"
#include "protocol/Clip.h"
#include "protocol/TypeLook.h"
#include "renderer/view/ColourMaps.h"
#include "renderer/view/Image.h"
#include "renderer/view/ShadingModel.h"
#include "renderer/data/ParticleSet.h"

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace glyphcast::reference {

// A double-precision CPU ray caster with the GPU renderer's camera, splat rule and shading
// model (renderer/view/ShadingModel.h), for small scenes (up to ~10^5 spheres). Each sphere is
// tested against the pixels of its exact projected bounding box only. Tests compare the GL
// images against it: coverage, depth order, silhouettes.
struct ReferenceImage {
    view::Image image;                    // colour, with viewDepth (world units, +inf = empty)
    std::vector<std::int64_t> ids;  // particle index per pixel, -1 where empty
};

struct ReferenceSettings {
    double splatThresholdPx = view::shading::kDefaultSplatThresholdPx;
    glm::dvec3 background{0.08, 0.09, 0.11};
    double nearPlane = 0.0;  // 0: fitted to the set's bounds, as glyphcast-render does
    // A set with a scalar attribute is coloured by it through this map over this range
    // (nullopt: the attribute's own), as FrameSettings colours a scene by its column.
    view::ColourMap colourMap = view::ColourMap::Viridis;
    std::optional<glm::dvec2> colourRange;
    std::array<std::uint32_t, 8> hiddenTypes{};  // as FrameSettings::hiddenTypes: not drawn
    protocol::Clip clip;  // as FrameSettings::clip (world coordinates)
    protocol::TypeLook look;  // as FrameSettings::look
    // Ambient occlusion as FrameSettings has it, found by sampling: aoRays cosine-weighted rays
    // from each pixel's point, against every sphere drawn (aoRadius 0: the same default reach).
    bool ambientOcclusion = false;
    double aoRadius = 0;
    int aoRays = 128;
};

ReferenceImage renderReference(const data::ParticleSet& set, const protocol::Camera& camera, int width, int height,
                               const ReferenceSettings& settings = {});

} // namespace glyphcast::reference