#pragma once

#include "renderer/view/ColourMaps.h"
#include "renderer/view/ViewParams.h"
#include "renderer/gl/GBuffer.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/ViewUniforms.h"

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace glyphcast::gl {

// Stage 4.2: one full-screen pass that shades the G-buffer (splats with the disc-mean shade),
// after, with ambient occlusion, one that finds each pixel's openness (ao.frag; the G-buffer's
// normals must have been written). Render thread only.
class DeferredShading {
public:
    DeferredShading();  // throws GlError
    struct Settings {
        glm::vec3 background{0.0f};
        // The G-buffer's words are column values: shown through `map` over `range`.
        bool column = false;
        view::ColourMap map = view::ColourMap::Viridis;
        glm::vec2 range{0.0f, 1.0f};
        std::array<std::uint32_t, 2> highlight{};  // glyph ids (particle index + 1; 0: none) drawn tinted and outlined
        float aoRadius = 0.0f;  // > 0: ambient occlusion within this reach (world units)
        // Line segments drawn over the shaded frame where no sphere is nearer (the simulation
        // cell's edges): vertex pairs relative to the eye in the scene's frame.
        std::vector<glm::vec3> outline;
        glm::vec3 outlineColour{0.85f, 0.87f, 0.9f};
    };
    void run(GBuffer& target, const view::ViewParams& view, const Settings& settings);
    // Whether a splat showed in the last run's picture (a pixel whose glyph was drawn as a
    // splat, not ray cast). Reads back 4 bytes: waits for the shading.
    bool splatsShown() const;

private:
    void drawOutline(GBuffer& target, const view::ViewParams& view, const Settings& settings);

    gl::Program program_, aoProgram_, outlineProgram_;
    ViewUniforms view_, aoView_, outlineView_;
    GLint outlineColour_ = -1;
    gl::Buffer outlineVertices_;
    std::size_t outlineCapacity_ = 0;
    gl::VertexArray outlineVao_;
    GLint background_, highlight_, column_, map_, range_, ao_, aoRadius_, aoReach_;
    gl::VertexArray vao_;
    gl::Buffer splatShown_;  // one uint, shade.frag's
};

} // namespace glyphcast::gl