#pragma once

#include "protocol/TypeLook.h"
#include "renderer/data/ParticleSet.h"

#include <array>
#include <cstdint>

namespace glyphcast::cpu {

// How a frame draws the particles: what the GL path's culling pass resolves per glyph
// (gl::ParticleLook and its type table), here on the host.
struct CastLook {
    std::array<float, 256> typeRadius{};       // a type's drawn radius (restyled)
    std::array<std::uint32_t, 256> typeWord{};  // its colour as the G-buffer word (RGBA8, alpha 255)
    float radiusScale = 1.0f;                   // particles' own radii times this
    float boxGrow = 0.0f;                       // how far a sphere may outgrow its loaded radius (world units)
    std::array<std::uint32_t, 8> hiddenTypes{};  // a bit a type: not drawn
    // The frame's colouring column in the scene's order (null: the particles' colours): its
    // value's bits are the word.
    const float* column = nullptr;
};

// The look of a frame of `set`: its types restyled by `look` (data::restyledTypes), the hidden
// types, and the growth the tree's boxes need (as the GL path's FrameRenderer::resolveLook);
// `maxRadius`: the set's largest loaded radius (gl::Scene::maxRadius).
CastLook makeCastLook(const data::ParticleSet& set, const protocol::TypeLook& look, const std::array<std::uint32_t, 8>& hiddenTypes, float maxRadius,
                      const float* column = nullptr);

} // namespace glyphcast::cpu
