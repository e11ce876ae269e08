#include "renderer/gl/DepthPyramid.h"

#include "renderer/gl/ShaderProgram.h"

#include <glm/common.hpp>

#include <algorithm>

namespace glyphcast::gl {
namespace {

int nextPowerOfTwo(int v) {
    int p = 1;
    while (p < v) p <<= 1;
    return p;
}

// Workgroups of 16 x 16 invocations, one invocation a 4 x 4 block of n texels.
GLuint groups(int n) { return static_cast<GLuint>((std::max((n + 3) / 4, 1) + 15) / 16); }

} // namespace

DepthPyramid::DepthPyramid()
    : build_(gl::buildProgram({"hzb_build.comp"})), fromDepth_(glGetUniformLocation(build_.id(), "uFromDepth")),
      depthSize_(glGetUniformLocation(build_.id(), "uDepthSize")), offset_(glGetUniformLocation(build_.id(), "uOffset")),
      size_(glGetUniformLocation(build_.id(), "uSize")), second_(glGetUniformLocation(build_.id(), "uSecond")),
      merge_(glGetUniformLocation(build_.id(), "uMerge")) {}

void DepthPyramid::build(GLuint depthTexture, int width, int height) {
    if (width != width_ || height != height_) {
        width_ = width;
        height_ = height;
        offsets_.clear();
        sizes_.clear();
        glm::ivec2 size(nextPowerOfTwo(width), nextPowerOfTwo(height));
        GLint offset = 0;
        for (;;) {
            offsets_.push_back(offset);
            sizes_.push_back(size);
            offset += size.x * size.y;
            if (size == glm::ivec2(1) || static_cast<int>(sizes_.size()) == kMaxLevels) break;
            size = glm::max(size / 2, glm::ivec2(1));
        }
        bytes_ = static_cast<std::size_t>(offset) * sizeof(float);
        buffer_ = gl::makeBuffer(nullptr, static_cast<GLsizeiptr>(bytes_));
    }
    glBindTextureUnit(0, depthTexture);
    glProgramUniform2i(build_.id(), depthSize_, width, height);
    buildLevels(true);
}

void DepthPyramid::refine() {
    if (sizes_.size() > 1) buildLevels(false);
}

void DepthPyramid::merge(GLuint depthTexture) {
    glBindTextureUnit(0, depthTexture);
    glProgramUniform2i(build_.id(), depthSize_, width_, height_);
    buildLevels(true, true);
}

void DepthPyramid::buildLevels(bool fromDepth, bool merge) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 9, buffer_.id());
    const GLuint p = build_.id();
    glUseProgram(p);
    glProgramUniform1i(p, merge_, merge ? 1 : 0);
    if (merge) glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_TEXTURE_FETCH_BARRIER_BIT | GL_FRAMEBUFFER_BARRIER_BIT);
    if (!fromDepth) glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    // From the depth: levels 0, 1 and 2 first; then (or from level 0) two levels a pass from the last one made.
    for (std::size_t level = 0; level + 1 < sizes_.size(); level += 2) {
        const std::size_t l1 = level + 1, l2 = std::min(level + 2, sizes_.size() - 1);
        const GLint offsets[3] = {offsets_[level], offsets_[l1], offsets_[l2]};
        const glm::ivec2 sizes[3] = {sizes_[level], sizes_[l1], sizes_[l2]};
        glProgramUniform1i(p, fromDepth_, fromDepth && level == 0);
        glProgramUniform1iv(p, offset_, 3, offsets);
        glProgramUniform2iv(p, size_, 3, &sizes[0].x);
        glProgramUniform1i(p, second_, l2 == level + 2);
        if (level > 0) glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        glDispatchCompute(groups(sizes_[level].x), groups(sizes_[level].y), 1);
    }
    if (fromDepth && sizes_.size() == 1) {  // a 1 x 1 frame: level 0 alone
        glProgramUniform1i(p, fromDepth_, 1);
        const GLint offsets[3] = {0, 0, 0};
        const glm::ivec2 sizes[3] = {sizes_[0], sizes_[0], sizes_[0]};
        glProgramUniform1iv(p, offset_, 3, offsets);
        glProgramUniform2iv(p, size_, 3, &sizes[0].x);
        glProgramUniform1i(p, second_, 0);
        glDispatchCompute(1, 1, 1);
    }
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
}

void DepthPyramid::bindFor(GLuint program) const {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 9, buffer_.id());
    glProgramUniform1i(program, glGetUniformLocation(program, "uHzbMaxLevel"), maxLevel());
    glProgramUniform1iv(program, glGetUniformLocation(program, "uHzbOffset"), static_cast<GLsizei>(offsets_.size()), offsets_.data());
    glProgramUniform2iv(program, glGetUniformLocation(program, "uHzbSize"), static_cast<GLsizei>(sizes_.size()), &sizes_[0].x);
}

std::vector<float> DepthPyramid::readLevel(int level) const {
    const glm::ivec2 s = sizes_[static_cast<std::size_t>(level)];
    std::vector<float> out(static_cast<std::size_t>(s.x) * static_cast<std::size_t>(s.y));
    glGetNamedBufferSubData(buffer_.id(), static_cast<GLintptr>(offsets_[static_cast<std::size_t>(level)]) * 4, static_cast<GLsizeiptr>(out.size() * 4), out.data());
    return out;
}

} // namespace glyphcast::gl