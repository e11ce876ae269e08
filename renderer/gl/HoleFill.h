#pragma once

#include "renderer/view/ShadingModel.h"
#include "renderer/view/ViewParams.h"
#include "renderer/gl/DepthPyramid.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/GlyphList.h"
#include "renderer/gl/ParticleWalk.h"
#include "renderer/gl/Scene.h"

#include <cstdint>
#include <vector>

namespace glyphcast::gl {

// The hole fill, between the HZB of the pre-pass and the cell and glyph tests (fill.comp over a
// ParticleWalk): writes the exact depths of a set of particles into HZB level 0 where they are
// nearer than the pre-pass, then rebuilds the pyramid above it. Nothing is drawn: every particle
// that fills a pixel passes the tests that follow and is drawn by the glyph pass, so the image
// is the same and the HZB gets the depth of this frame's surface before anything is tested
// against it.
//
// Why: last frame's owners, drawn with a camera that moved, leave one-pixel gaps where a crystal
// of touching spheres shows deeper layers that other glyphs own now; each gap reads "infinitely
// far" in the HZB and lets every cell and glyph behind it through (docs/RENDERING.md, "A moving
// camera"). The set to fill with is the blocks of last frame's owners (ownerBlocks): the glyphs
// just behind and beside them, which own the new gaps; on a first frame, the nearest cells.
// Render thread only.
class HoleFill {
public:
    HoleFill();  // throws GlError

    struct Settings {
        GLuint ownerBits = 0;  // particles drawn already (the pre-pass): skipped
        ParticleLook look;  // types not drawn (no occluders either), their radii
        float splatThresholdPx = view::shading::kDefaultSplatThresholdPx;
        std::uint64_t chunkParticles = ParticleWalk::kChunkParticles;
    };
    struct Counts {
        std::uint64_t fillers = 0;       // glyphs that filled at least one pixel
        std::uint64_t filledPixels = 0;  // pixel writes
    };

    // Fills `pyramid` (built from the pre-pass depth) with the particles of `ranges`, then refines it.
    void run(const Scene& scene, const std::vector<ParticleRange>& ranges, const view::ViewParams& view, const Settings& settings, DepthPyramid& pyramid);
    // The same with the first `count` glyphs of a list.
    void run(const GlyphList& list, std::size_t count, const view::ViewParams& view, float splatThresholdPx, DepthPyramid& pyramid);
    // What the runs since resetCounts() did (reads back: waits for them).
    void resetCounts();
    Counts counts() const;

    // The blocks of the ray-cast glyphs of `owners` (their first `count`) under `view`, as ranges,
    // at most `maxParticles` of them: the next frame's set to fill with.
    std::vector<ParticleRange> ownerBlocks(const Scene& scene, const GlyphList& owners, std::size_t count, const view::ViewParams& view,
                                           float splatThresholdPx, std::uint64_t maxParticles);

private:
    ParticleProgram program_;  // fill.comp
    ParticleWalk walk_;
    gl::Program listProgram_;  // fill.comp with FILL_FROM_LIST
    ViewUniforms listView_;
    GLint listMaxPixels_, listCount_;
    gl::Program blocksProgram_;  // owner_blocks.comp
    ViewUniforms blocksView_;
    GLint maxPixels_, blocksCount_, blocksFirst_, blocksCells_;
    gl::Buffer stats_, blockBits_;
    std::size_t blockWords_ = 0;
    std::size_t groupLimit_ = 64;
};

} // namespace glyphcast::gl