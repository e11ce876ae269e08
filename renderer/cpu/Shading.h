#pragma once

#include "renderer/view/ColourMaps.h"
#include "renderer/view/GBufferLayers.h"
#include "renderer/view/Image.h"

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <array>
#include <cstdint>

namespace glyphcast::cpu {

// What the shading of a frame on the host needs: the GL shading pass's settings
// (gl::DeferredShading::Settings) without ambient occlusion or the cell outline, which stay the
// GL pass's.
struct ShadeSettings {
    glm::vec3 background{0.0f};
    bool column = false;  // the words are column values, shown through `map` over `range`
    view::ColourMap map = view::ColourMap::Viridis;
    glm::vec2 range{0.0f, 1.0f};
    std::array<std::uint32_t, 2> highlight{};  // glyph ids tinted and ringed (0: none)
};

// One pixel of shadeLayers but for the highlight's ring (which reads the pixels around): what
// the ray caster shades a tile's pixels with as it writes them (RayCaster::cast).
void shadePixel(std::uint32_t id, std::uint32_t word, float nDotV, const ShadeSettings& settings, std::uint8_t* rgba);

// shade.frag on the host, on `threads` threads: the layers' pixels (rows bottom-up) shaded into
// `out` (RGBA8, rows top-down, as gl::GBuffer::read gives it) with the one shading model
// (view/ShadingModel.h): the CPU renderer's frames need no upload then. On llvmpipe the GL pass
// costs more than the cast itself at 1024 x 1024 (docs/BENCHMARKS.md, "The CPU renderer").
void shadeLayers(const view::GBufferLayers& layers, const ShadeSettings& settings, view::Image& out, unsigned threads);

} // namespace glyphcast::cpu
