#pragma once

#include "renderer/view/ShadingModel.h"
#include "renderer/view/ViewParams.h"
#include "renderer/gl/DepthPyramid.h"
#include "renderer/gl/GlyphList.h"
#include "renderer/gl/GpuParticles.h"
#include "renderer/gl/ParticleWalk.h"

#include <cstdint>
#include <vector>

namespace glyphcast::gl {

// Stage 4.1's per-glyph half, as a compute pass (cull.comp over a ParticleWalk): resolves each
// particle of the given ranges into a glyph (radius, colour), drops those behind the near plane
// or off screen (testView) and those behind the HZB by their nearest depth (testHzb: blocks
// first, by their boxes), and appends the rest to a GlyphList. With ownerBits, particles marked
// there (already drawn this frame) are skipped. Render thread only.
class GlyphCulling {
public:
    static constexpr std::uint64_t kChunkParticles = ParticleWalk::kChunkParticles;

    struct Settings {
        bool testView = true;
        bool testHzb = false;
        const ScalarColumn* column = nullptr;  // the glyphs' words: its values (else their colours)
        ParticleLook look;  // types skipped, their colours and radii
        float splatThresholdPx = view::shading::kDefaultSplatThresholdPx;
        const DepthPyramid* hzb = nullptr;  // required with testHzb
        GLuint ownerBits = 0;               // a bitset by particle index, or 0
        bool ownersOnly = false;            // with ownerBits: only the particles it marks (else those it does not)
        // With testHzb: culled glyphs that would pass nearer by this many radii are appended
        // here, as many as it holds (cull.comp, "near misses").
        GlyphList* nearMisses = nullptr;
        float nearMissRadii = 2.0f;
        std::uint64_t chunkParticles = kChunkParticles;  // smaller in tests, to run many chunks on small data
    };

    GlyphCulling();  // throws GlError

    // Appends to `out`, as many as it holds: its count then says how many passed (more than its
    // capacity when it overflowed; the caller culls again in smaller batches).
    void run(const GpuParticles& particles, GLuint blockBoxes, const std::vector<ParticleRange>& ranges, const view::ViewParams& view,
             const Settings& settings, GlyphList& out);
    // The second round (recull.comp): the first `count` glyphs of `in` tested against `hzb`
    // again, the survivors written to `out` (emptied first; it must hold `count`), near misses
    // appended to `nearMisses` as in run().
    void recull(const GlyphList& in, std::size_t count, const view::ViewParams& view, float splatThresholdPx, const DepthPyramid& hzb, GlyphList& out,
                GlyphList* nearMisses = nullptr, float nearMissRadii = 2.0f);

    // The first `count` glyphs of `list` given the words of another colouring: `column`'s values
    // (null: the particles' colours), as run() would write them now (recolour.comp).
    // typeTable: the frame's (ParticleLook::typeTable; 0: the scene's own).
    void recolour(const GpuParticles& particles, const ScalarColumn* column, GLuint typeTable, GlyphList& list, std::size_t count);

private:
    ParticleProgram program_;  // cull.comp
    ParticleWalk walk_;
    GLint testView_, testHzb_, ownersOnly_, nearMissRadii_, nearMissCapacity_, capacity_;
    gl::Program recullProgram_;  // recull.comp
    ViewUniforms recullView_;
    GLint recullCount_, recullFirst_, recullNearMissRadii_, recullNearMissCapacity_;
    gl::Program recolourProgram_;  // recolour.comp
    GLint recolourCount_, recolourFirst_, recolourChunkBase_, recolourChunkCount_, recolourHasTypes_, recolourHasColours_, recolourByScalar_;
    gl::Buffer dummy_;
    void bindNearMisses(GLuint program, GLint radii, GLint capacity, GlyphList* nearMisses, float nearMissRadii, const GlyphList& fallback);
};

} // namespace glyphcast::gl