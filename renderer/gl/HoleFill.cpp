#include "renderer/gl/HoleFill.h"

#include "renderer/view/ShadingModel.h"
#include "renderer/gl/Device.h"
#include "renderer/gl/Dispatch.h"
#include "renderer/gl/ShaderProgram.h"

#include <algorithm>

namespace glyphcast::gl {
namespace {

// Glyphs whose pixel rectangle is larger fill nothing: a loop over their pixels would hold up
// the pass, and glyphs that big are few and drawn anyway.
constexpr GLint kMaxFillPixels = 32 * 32;

} // namespace

HoleFill::HoleFill()
    : program_("fill.comp"), listProgram_(gl::buildProgram({"fill.comp"}, view::shading::glslDefines() + "#define FILL_FROM_LIST 1\n")), listView_(listProgram_.id()),
      listMaxPixels_(glGetUniformLocation(listProgram_.id(), "uMaxFillPixels")), listCount_(glGetUniformLocation(listProgram_.id(), "uCount")),
      blocksProgram_(gl::buildProgram({"owner_blocks.comp"}, view::shading::glslDefines())), blocksView_(blocksProgram_.id()),
      maxPixels_(glGetUniformLocation(program_.id(), "uMaxFillPixels")), blocksCount_(glGetUniformLocation(blocksProgram_.id(), "uCount")),
      blocksFirst_(glGetUniformLocation(blocksProgram_.id(), "uFirst")), blocksCells_(glGetUniformLocation(blocksProgram_.id(), "uCells")) {
    const GlyphCommand zero{};
    stats_ = gl::makeBuffer(&zero, sizeof zero, GL_DYNAMIC_STORAGE_BIT);
    groupLimit_ = gl::loopingGroupLimit(gl::softwareRasterizer());
}

void HoleFill::resetCounts() {
    const GlyphCommand zero{};
    glNamedBufferSubData(stats_.id(), 0, sizeof zero, &zero);
}

void HoleFill::run(const Scene& scene, const std::vector<ParticleRange>& ranges, const view::ViewParams& view, const Settings& settings, DepthPyramid& pyramid) {
    glProgramUniform1i(program_.id(), maxPixels_, kMaxFillPixels);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 14, pyramid.buffer());
    ParticleWalk::Settings walk;
    walk.hzb = &pyramid;
    walk.testBlocks = true;
    walk.ownerBits = settings.ownerBits;
    walk.look = settings.look;
    walk.splatThresholdPx = settings.splatThresholdPx;
    walk.chunkParticles = settings.chunkParticles;
    walk_.run(program_, scene.gpu(), scene.blockBoxes(), ranges, view, walk, stats_.id());
    pyramid.refine();
}

void HoleFill::run(const GlyphList& list, std::size_t count, const view::ViewParams& view, float splatThresholdPx, DepthPyramid& pyramid) {
    if (count == 0) return;
    const GLuint p = listProgram_.id();
    listView_.set(view, splatThresholdPx);
    pyramid.bindFor(p);
    glProgramUniform1i(p, listMaxPixels_, kMaxFillPixels);
    glProgramUniform1ui(p, listCount_, static_cast<GLuint>(count));
    glUseProgram(p);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, list.glyphs());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, stats_.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 14, pyramid.buffer());
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    // Workgroups that loop over the list (grid stride): on llvmpipe each costs microseconds.
    glDispatchCompute(static_cast<GLuint>(std::min<std::size_t>(groupLimit_, (count + 127) / 128)), 1, 1);
    pyramid.refine();
}

HoleFill::Counts HoleFill::counts() const {
    GlyphCommand c{};
    glGetNamedBufferSubData(stats_.id(), 0, sizeof c, &c);
    return {c.rayCast, c.splatted};  // fill.comp's fillers and filledPixels, in the same slots
}

std::vector<ParticleRange> HoleFill::ownerBlocks(const Scene& scene, const GlyphList& owners, std::size_t count, const view::ViewParams& view,
                                                 float splatThresholdPx, std::uint64_t maxParticles) {
    std::vector<ParticleRange> ranges;
    const data::CellGrid& grid = scene.grid();
    if (count == 0 || grid.blocks().empty()) return ranges;
    const std::size_t words = (grid.blocks().size() + 31) / 32;
    if (words > blockWords_) {
        blockWords_ = words;
        blockBits_ = gl::makeBuffer(nullptr, static_cast<GLsizeiptr>(words * sizeof(std::uint32_t)));
    }
    const std::uint32_t zero = 0;
    glClearNamedBufferSubData(blockBits_.id(), GL_R32UI, 0, static_cast<GLsizeiptr>(words * sizeof(std::uint32_t)), GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    const GLuint p = blocksProgram_.id();
    blocksView_.set(view, splatThresholdPx);
    glProgramUniform1ui(p, blocksCount_, static_cast<GLuint>(count));
    glProgramUniform1ui(p, blocksCells_, scene.cellStartCount());
    glUseProgram(p);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, owners.glyphs());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, scene.cellStarts());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, blockBits_.id());
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    gl::dispatchSliced(count, 128, [&](GLuint first) { glProgramUniform1ui(p, blocksFirst_, first); });
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    std::vector<std::uint32_t> bits(words);
    glGetNamedBufferSubData(blockBits_.id(), 0, static_cast<GLsizeiptr>(words * sizeof(std::uint32_t)), bits.data());

    std::uint64_t taken = 0;
    for (const data::GridCell& cell : grid.cells()) {
        if (cell.count == 0) continue;
        const std::uint64_t blocks = (cell.count + data::kBlockParticles - 1) / data::kBlockParticles;
        bool extending = false;  // the last range is this cell's and ends where block k begins
        for (std::uint64_t k = 0; k < blocks; ++k) {
            const std::uint64_t b = cell.firstBlock + k;
            if (!(bits[b / 32] >> (b % 32) & 1u)) {
                extending = false;
                continue;
            }
            const std::uint64_t begin = cell.begin + k * data::kBlockParticles;
            const std::uint64_t n = std::min(data::kBlockParticles, cell.begin + cell.count - begin);
            if (extending) ranges.back().count += n;
            else ranges.push_back({begin, n, b});
            extending = true;
            taken += n;
            if (taken >= maxParticles) return ranges;
        }
    }
    return ranges;
}

} // namespace glyphcast::gl