#pragma once

#include "renderer/ViewParams.h"
#include "renderer/data/CellGrid.h"
#include "renderer/gl/DepthPyramid.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/GlyphList.h"
#include "renderer/gl/GpuParticles.h"
#include "renderer/gl/ViewUniforms.h"

#include <cstdint>
#include <vector>

namespace glyphcast {

// A cell's particles to process: a run of consecutive particles and the cell's first block.
struct ParticleRange {
    std::uint64_t begin = 0;
    std::uint64_t count = 0;
    std::uint64_t firstBlock = 0;
};

// Stage 4.1's per-glyph half, as a compute pass: resolves each particle of the given ranges
// into a glyph (radius, colour), drops those behind the near plane or off screen (testView)
// and those behind the HZB by their nearest depth (testHzb), and appends the rest to a
// GlyphList. With ownerBits, particles marked there (already drawn this frame) are skipped.
// With testHzb, each block of kBlockParticles is first tested as a whole by its box
// (cull_blocks.comp): a hidden block costs one test instead of 128, and only the items of blocks
// that may show reach the per-glyph pass. Particle buffers are bound in ranges of at most
// kChunkParticles, so sets of any size stay within the 128 MiB shader-storage binding limit.
// Render thread only.
class GlyphCulling {
public:
    static constexpr std::uint64_t kChunkParticles = 8u << 20;
    static constexpr std::uint64_t kMaxWorkItem = kBlockParticles;  // a work item: at most one block, one workgroup's lanes

    struct Settings {
        bool testView = true;
        bool testHzb = false;
        bool colourByScalar = false;
        float splatThresholdPx = 1.0f;
        const DepthPyramid* hzb = nullptr;  // required with testHzb
        GLuint ownerBits = 0;               // a bitset by particle index, or 0
        std::uint64_t chunkParticles = kChunkParticles;  // smaller in tests, to run many chunks on small data
    };

    GlyphCulling();  // throws GlError

    // Appends to `out`, which must have room for every particle of `ranges`.
    void run(const GpuParticles& particles, GLuint blockBoxes, const std::vector<ParticleRange>& ranges, const ViewParams& view,
             const Settings& settings, GlyphList& out);

private:
    gl::Program program_, blockProgram_;  // cull.comp, cull_blocks.comp
    ViewUniforms view_, blockView_;
    std::size_t groupLimit_;
    GLint positionShift_, typeShift_, radiusShift_, colourShift_, scalarShift_, hasTypes_, hasRadii_, hasColours_, colourByScalar_,
        scalarRange_, testView_, testHzb_, particleBase_, skipOwners_, quantized_, itemBegin_, itemCount_, blockTestHzb_, listedMax_;
    gl::Buffer work_, listed_, dummy_;
    std::size_t workCapacity_ = 0;
    GLint alignment_ = 256;
};

} // namespace glyphcast
