#include "renderer/cpu/Shading.h"

#include "renderer/cpu/Parallel.h"
#include "renderer/view/ShadingModel.h"

#include <glm/common.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <vector>

namespace glyphcast::cpu {
namespace {

namespace sm = view::shading;
const glm::vec3 kHighlight(1.0f, 0.78f, 0.1f);  // shade.frag's

std::uint8_t toByte(float v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

// d^kShininess by squaring (kShininess is 40).
float specularOf(float d) {
    static_assert(sm::kShininess == 40.0f, "specularOf raises to the 40th power");
    const float d2 = d * d, d4 = d2 * d2, d8 = d4 * d4, d16 = d8 * d8, d32 = d16 * d16;
    return d32 * d8;
}

struct Shader {
    const view::GBufferLayers& l;
    const ShadeSettings& s;
    view::Image& out;

    bool highlighted(std::uint32_t id) const { return id != 0 && (id == s.highlight[0] || id == s.highlight[1]); }

    bool nearHighlight(int x, int y) const {
        for (int dy = -2; dy <= 2; ++dy)
            for (int dx = -2; dx <= 2; ++dx) {
                const int qx = x + dx, qy = y + dy;
                if ((dx || dy) && qx >= 0 && qy >= 0 && qx < l.width && qy < l.height &&
                    highlighted(l.ids[static_cast<std::size_t>(qy) * static_cast<std::size_t>(l.width) + static_cast<std::size_t>(qx)]))
                    return true;
            }
        return false;
    }

    void row(int y) const {
        const bool anyHighlight = s.highlight[0] != 0 || s.highlight[1] != 0;
        std::uint8_t* px = out.rgba.data() + static_cast<std::size_t>(l.height - 1 - y) * static_cast<std::size_t>(l.width) * 4;
        const std::size_t first = static_cast<std::size_t>(y) * static_cast<std::size_t>(l.width);
        for (int x = 0; x < l.width; ++x, px += 4) {
            const std::size_t at = first + static_cast<std::size_t>(x);
            const std::uint32_t id = l.ids[at];
            if (anyHighlight && !highlighted(id) && nearHighlight(x, y)) {  // the ring
                px[0] = toByte(kHighlight.r);
                px[1] = toByte(kHighlight.g);
                px[2] = toByte(kHighlight.b);
                px[3] = 255;
                continue;
            }
            shadePixel(id, l.words[at], std::bit_cast<float>(l.nDotV[at]), s, px);
        }
    }
};

} // namespace

void shadePixel(std::uint32_t id, std::uint32_t word, float nv, const ShadeSettings& s, std::uint8_t* px) {
    glm::vec3 c;
    if (id == 0) {
        c = s.background;
    } else {
        glm::vec3 albedo = s.column ? glm::vec3(view::colourOf(s.map, std::bit_cast<float>(word), s.range.x, s.range.y))
                                    : glm::vec3(static_cast<float>(word & 0xffu), static_cast<float>((word >> 8) & 0xffu), static_cast<float>((word >> 16) & 0xffu)) / 255.0f;
        if (id == s.highlight[0] || id == s.highlight[1]) albedo = glm::mix(albedo, kHighlight, 0.6f);
        if (nv < -0.5f) {
            for (int k = 0; k < 3; ++k) c[k] = sm::shadeSplat(albedo[k]);
        } else {
            const float d = std::max(nv, 0.0f), spec = sm::kSpecular * specularOf(d), lit = sm::kAmbient + sm::kDiffuse * d;
            c = albedo * lit + spec;
        }
    }
    px[0] = toByte(c.r);
    px[1] = toByte(c.g);
    px[2] = toByte(c.b);
    px[3] = 255;
}

void shadeLayers(const view::GBufferLayers& l, const ShadeSettings& s, view::Image& out, unsigned threads) {
    out.width = l.width;
    out.height = l.height;
    out.rgba.resize(static_cast<std::size_t>(l.width) * static_cast<std::size_t>(l.height) * 4);
    out.viewDepth.clear();
    const Shader shader{l, s, out};
    parallelFor(static_cast<std::size_t>(std::max(l.height, 0)), threads, [&](std::size_t y, unsigned) { shader.row(static_cast<int>(y)); });
}

} // namespace glyphcast::cpu
