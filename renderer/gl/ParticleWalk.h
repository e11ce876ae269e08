#pragma once

#include "renderer/view/ShadingModel.h"
#include "renderer/view/ViewParams.h"
#include "renderer/data/CellGrid.h"
#include "renderer/gl/DepthPyramid.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/GpuParticles.h"
#include "renderer/gl/ScalarColumn.h"
#include "renderer/gl/ViewUniforms.h"

#include <array>
#include <cstdint>
#include <vector>

namespace glyphcast::gl {

// A cell's particles to process: a run of consecutive particles and the cell's first block.
struct ParticleRange {
    std::uint64_t begin = 0;
    std::uint64_t count = 0;
    std::uint64_t firstBlock = 0;
};

// A per-glyph compute program built on particle_walk.glsl (cull.comp, fill.comp), with the
// uniforms ParticleWalk sets looked up once.
//
// How the frame draws the particles' types: which it skips, the colours and radii it gives them
// (a type table of the frame's own, or the scene's), a scale on particles' own radii, and how
// far block boxes must grow to hold spheres grown past the radii they were fitted to.
struct ParticleLook {
    std::array<std::uint32_t, 8> hiddenTypes{};  // a bit a type index: its particles are skipped
    GLuint typeTable = 0;       // 256 x vec4 (colour, radius), std140 (0: the scene's own)
    float radiusScale = 1.0f;   // particles' own radii times this (a typeTable's radii come scaled)
    float boxGrow = 0.0f;       // world units
};

class ParticleProgram {
public:
    explicit ParticleProgram(const char* file);  // throws GlError
    GLuint id() const { return program_.id(); }
    const ViewUniforms& view() const { return view_; }

private:
    friend class ParticleWalk;
    gl::Program program_;
    ViewUniforms view_;
    GLint positionShift_, typeShift_, radiusShift_, colourShift_, scalarShift_, hasTypes_, hasRadii_, hasColours_, colourByScalar_, hiddenTypes_,
        particleBase_, skipOwners_, quantized_, listedMax_, radiusScale_;
};

// Walks the particles of some ranges with a ParticleProgram, in work items of at most one block
// of kBlockParticles, binding the particle arrays in chunks of at most kChunkParticles (sets of any
// size stay within the 128 MiB shader-storage binding limit). For each chunk a block pass
// (cull_blocks.comp, one invocation an item) lists the items to walk: with an HZB, only those
// whose block box may show (a hidden block costs one test instead of 128, and counts its particles
// as culled in the stats buffer); then the program runs, each workgroup taking listed items in
// turn (64 workgroups on a CPU rasteriser, one an item on a GPU). Render thread only.
class ParticleWalk {
public:
    static constexpr std::uint64_t kChunkParticles = GpuParticles::kChunkParticles;
    static constexpr std::uint64_t kMaxWorkItem = data::kBlockParticles;  // a work item: at most one block, one workgroup's lanes

    struct Settings {
        const DepthPyramid* hzb = nullptr;  // bound for the program; with testBlocks, blocks are tested against it
        bool testBlocks = false;
        GLuint ownerBits = 0;  // a bitset by particle index whose particles the program skips, or 0
        // The column whose values the program writes as the glyphs' words (null: their colours).
        const ScalarColumn* column = nullptr;
        ParticleLook look;
        float splatThresholdPx = view::shading::kDefaultSplatThresholdPx;
        std::uint64_t chunkParticles = kChunkParticles;  // smaller in tests, to run many chunks on small data
    };

    ParticleWalk();  // throws GlError

    // The caller binds what the program writes; `stats` (a GlyphCommand-shaped buffer, binding 7)
    // takes the block pass's counts. Ends with a barrier for everything that reads the results.
    void run(const ParticleProgram& program, const GpuParticles& particles, GLuint blockBoxes, const std::vector<ParticleRange>& ranges,
             const view::ViewParams& view, const Settings& settings, GLuint stats);

private:
    gl::Program blockProgram_;  // cull_blocks.comp
    ViewUniforms blockView_;
    std::size_t groupLimit_;
    GLint itemBegin_, itemCount_, blockTestHzb_, blockGrow_;
    gl::Buffer work_, listed_, dummy_;
    std::size_t workCapacity_ = 0;
    GLint alignment_ = 256;
};

} // namespace glyphcast::gl