#include "renderer/gl/ParticleWalk.h"

#include "renderer/view/ShadingModel.h"
#include "renderer/gl/Device.h"
#include "renderer/gl/GlError.h"
#include "renderer/gl/ShaderProgram.h"

#include <algorithm>
#include <string>

namespace glyphcast::gl {

namespace {

gl::Program buildWalkProgram(const char* file) {
    // Checked first so that a driver without them says so instead of printing a compile log.
    for (const char* ext : {"GL_ARB_shader_ballot", "GL_ARB_gpu_shader_int64"})
        if (!epoxy_has_gl_extension(ext))
            throw GlError(std::string("the culling passes need the OpenGL extension ") + ext +
                          " (Mesa llvmpipe, NVIDIA, AMD and Intel drivers have it); this driver does not");
    return gl::buildProgram({file}, view::shading::glslDefines());
}

} // namespace

ParticleProgram::ParticleProgram(const char* file) : program_(buildWalkProgram(file)), view_(program_.id()) {
    const GLuint p = program_.id();
    positionShift_ = glGetUniformLocation(p, "uPositionShift");
    typeShift_ = glGetUniformLocation(p, "uTypeShift");
    radiusShift_ = glGetUniformLocation(p, "uRadiusShift");
    colourShift_ = glGetUniformLocation(p, "uColourShift");
    scalarShift_ = glGetUniformLocation(p, "uScalarShift");
    hasTypes_ = glGetUniformLocation(p, "uHasTypes");
    hasRadii_ = glGetUniformLocation(p, "uHasRadii");
    hasColours_ = glGetUniformLocation(p, "uHasColours");
    colourByScalar_ = glGetUniformLocation(p, "uColourByScalar");
    hiddenTypes_ = glGetUniformLocation(p, "uHiddenTypes");
    particleBase_ = glGetUniformLocation(p, "uParticleBase");
    skipOwners_ = glGetUniformLocation(p, "uSkipOwners");
    quantized_ = glGetUniformLocation(p, "uQuantized");
    listedMax_ = glGetUniformLocation(p, "uListedMax");
    radiusScale_ = glGetUniformLocation(p, "uRadiusScale");
}

ParticleWalk::ParticleWalk()
    : blockProgram_(buildWalkProgram("cull_blocks.comp")), blockView_(blockProgram_.id()), groupLimit_(gl::loopingGroupLimit(gl::softwareRasterizer())) {
    itemBegin_ = glGetUniformLocation(blockProgram_.id(), "uItemBegin");
    itemCount_ = glGetUniformLocation(blockProgram_.id(), "uItemCount");
    blockTestHzb_ = glGetUniformLocation(blockProgram_.id(), "uTestHzb");
    blockGrow_ = glGetUniformLocation(blockProgram_.id(), "uBoxGrow");
    glGetIntegerv(GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT, &alignment_);
    const std::uint32_t zeros[4] = {0, 0, 0, 0};
    dummy_ = gl::makeBuffer(zeros, sizeof zeros);
}

void ParticleWalk::run(const ParticleProgram& program, const GpuParticles& particles, GLuint blockBoxes, const std::vector<ParticleRange>& ranges,
                       const view::ViewParams& view, const Settings& settings, GLuint stats) {
    const ParticleProgram& g = program;
    const GLuint p = g.id(), bp = blockProgram_.id();
    g.view().set(view, settings.splatThresholdPx);
    blockView_.set(view, settings.splatThresholdPx);
    glProgramUniform1i(bp, blockTestHzb_, settings.testBlocks && settings.hzb);
    glProgramUniform1i(p, g.hasTypes_, particles.hasTypes());
    glProgramUniform1i(p, g.hasRadii_, particles.hasRadii());
    glProgramUniform1i(p, g.hasColours_, particles.hasColours());
    const ScalarColumn* column = settings.column && settings.column->count() == particles.count() ? settings.column : nullptr;
    glProgramUniform1i(p, g.colourByScalar_, column != nullptr);
    glProgramUniform4uiv(p, g.hiddenTypes_, 2, settings.look.hiddenTypes.data());
    glProgramUniform1f(p, g.radiusScale_, settings.look.radiusScale);
    glProgramUniform1f(bp, blockGrow_, settings.look.boxGrow);
    glProgramUniform1i(p, g.skipOwners_, settings.ownerBits != 0);
    glProgramUniform1i(p, g.quantized_, particles.quantized());
    glBindBufferBase(GL_UNIFORM_BUFFER, 0, settings.look.typeTable ? settings.look.typeTable : particles.typeTable());
    if (settings.hzb) {
        settings.hzb->bindFor(p);
        settings.hzb->bindFor(bp);
    } else {
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 9, dummy_.id());
    }
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, stats);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 10, blockBoxes ? blockBoxes : dummy_.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 11, settings.ownerBits ? settings.ownerBits : dummy_.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 12, particles.quantized() ? particles.lattices() : dummy_.id());

    // Work items per chunk of settings.chunkParticles, each at most kMaxWorkItem particles of one
    // range; no chunk crosses the end of one of the particles' buffers (GpuParticles' chunks).
    const std::uint64_t chunkSize = std::clamp<std::uint64_t>(settings.chunkParticles, 1, kChunkParticles);
    struct Chunk {
        std::uint64_t first = 0, last = 0;  // particle span covered by the items
        std::size_t itemBegin = 0, itemEnd = 0;
    };
    std::vector<std::uint32_t> items;  // (first relative to the chunk, count, block, 0)
    std::vector<Chunk> chunks;
    for (const ParticleRange& r : ranges) {
        for (std::uint64_t b = r.begin; b < r.begin + r.count;) {
            const std::uint64_t storageStart = b / GpuParticles::kChunkParticles * GpuParticles::kChunkParticles;
            const std::uint64_t chunkStart = std::max(b / chunkSize * chunkSize, storageStart);
            const std::uint64_t chunkEnd = std::min(b / chunkSize * chunkSize + chunkSize, storageStart + GpuParticles::kChunkParticles);
            const std::uint64_t block = r.firstBlock + (b - r.begin) / data::kBlockParticles;
            const std::uint64_t blockEnd = r.begin + (block - r.firstBlock + 1) * data::kBlockParticles;
            const std::uint64_t end = std::min({r.begin + r.count, blockEnd, chunkEnd});
            if (chunks.empty() || chunks.back().first != chunkStart) {
                if (!chunks.empty()) chunks.back().itemEnd = items.size() / 4;
                chunks.push_back({chunkStart, chunkStart, items.size() / 4, 0});
            }
            chunks.back().last = std::max(chunks.back().last, end);
            items.insert(items.end(), {static_cast<std::uint32_t>(b - chunkStart), static_cast<std::uint32_t>(end - b), static_cast<std::uint32_t>(block), 0u});
            b = end;
        }
    }
    if (chunks.empty()) return;
    chunks.back().itemEnd = items.size() / 4;
    if (items.size() > workCapacity_) {
        workCapacity_ = items.size() * 2;
        work_ = gl::makeBuffer(nullptr, static_cast<GLsizeiptr>(workCapacity_ * sizeof(std::uint32_t)), GL_DYNAMIC_STORAGE_BIT);
        // The listed items of one chunk: a count, then indices into the work items.
        listed_ = gl::makeBuffer(nullptr, static_cast<GLsizeiptr>((workCapacity_ / 4 + 1) * sizeof(std::uint32_t)), GL_DYNAMIC_STORAGE_BIT);
    }
    glNamedBufferSubData(work_.id(), 0, static_cast<GLsizeiptr>(items.size() * sizeof(std::uint32_t)), items.data());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, work_.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 13, listed_.id());

    const auto align = static_cast<std::uint64_t>(alignment_);
    // Binds [first, last) of an array with `elementBytes` per particle; returns the shift, in
    // units of `unitBytes` (4: words, 2: halfwords, 1: bytes), of particle `first` from the bound start.
    auto bindRange = [&](GLuint binding, GLuint buffer, std::uint64_t elementBytes, std::uint64_t first, std::uint64_t last, std::uint64_t unitBytes) -> GLuint {
        if (!buffer) {
            glBindBufferBase(GL_SHADER_STORAGE_BUFFER, binding, dummy_.id());
            return 0;
        }
        const std::uint64_t start = first * elementBytes / align * align;
        const std::uint64_t end = (last * elementBytes + 3) / 4 * 4;
        glBindBufferRange(GL_SHADER_STORAGE_BUFFER, binding, buffer, static_cast<GLintptr>(start), static_cast<GLsizeiptr>(end - start));
        const std::uint64_t shift = first * elementBytes - start;
        return static_cast<GLuint>(shift / unitBytes);
    };
    for (const Chunk& c : chunks) {
        const std::uint64_t positionUnit = particles.quantized() ? 2 : 4;
        // The buffers of the particles' chunk that holds this one, bound from its first particle.
        const std::size_t k = c.first / GpuParticles::kChunkParticles;
        const std::uint64_t first = c.first - k * GpuParticles::kChunkParticles, last = c.last - k * GpuParticles::kChunkParticles;
        glProgramUniform1ui(p, g.positionShift_, bindRange(1, particles.positions(k), particles.positionBytes(), first, last, positionUnit));
        glProgramUniform1ui(p, g.typeShift_, bindRange(2, particles.types(k), 1, first, last, 1));
        glProgramUniform1ui(p, g.radiusShift_, bindRange(3, particles.radii(k), 4, first, last, 4));
        glProgramUniform1ui(p, g.colourShift_, bindRange(4, particles.colours(k), 4, first, last, 4));
        glProgramUniform1ui(p, g.scalarShift_, bindRange(5, column ? column->buffer(k) : 0, 4, first, last, 4));
        glProgramUniform1ui(p, g.particleBase_, static_cast<GLuint>(c.first));
        // The chunk's items whose block may show (all of them without the HZB test) ...
        const std::uint32_t zero = 0;
        glClearNamedBufferSubData(listed_.id(), GL_R32UI, 0, sizeof zero, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
        const std::size_t itemCount = c.itemEnd - c.itemBegin;
        glUseProgram(bp);
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        constexpr std::size_t kItemsADispatch = 65535 * 64;  // the group count limit, 64 items a group
        for (std::size_t at = c.itemBegin; at < c.itemEnd; at += kItemsADispatch) {
            const std::size_t n = std::min(kItemsADispatch, c.itemEnd - at);
            glProgramUniform1ui(bp, itemBegin_, static_cast<GLuint>(at));
            glProgramUniform1ui(bp, itemCount_, static_cast<GLuint>(n));
            glDispatchCompute(static_cast<GLuint>((n + 63) / 64), 1, 1);
        }
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        // ... then their glyphs, each workgroup taking items in turn.
        glProgramUniform1ui(p, g.listedMax_, static_cast<GLuint>(itemCount));
        glUseProgram(p);
        glDispatchCompute(static_cast<GLuint>(std::min(groupLimit_, itemCount)), 1, 1);
    }
    glMemoryBarrier(GL_VERTEX_ATTRIB_ARRAY_BARRIER_BIT | GL_COMMAND_BARRIER_BIT | GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
}

} // namespace glyphcast::gl