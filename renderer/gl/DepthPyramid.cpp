#include "renderer/gl/DepthPyramid.h"

#include "renderer/gl/ShaderProgram.h"

#include <glm/common.hpp>

#include <algorithm>

namespace glyphcast {
namespace {

int nextPowerOfTwo(int v) {
    int p = 1;
    while (p < v) p <<= 1;
    return p;
}

GLuint groups(int n) { return static_cast<GLuint>((n + 15) / 16); }

} // namespace

DepthPyramid::DepthPyramid()
    : init_(gl::buildProgram({"hzb_init.comp"})), reduce_(gl::buildProgram({"hzb_reduce.comp"})),
      depthSize_(glGetUniformLocation(init_.id(), "uDepthSize")), levelSize_(glGetUniformLocation(init_.id(), "uLevelSize")),
      finerOffset_(glGetUniformLocation(reduce_.id(), "uFinerOffset")), finerSize_(glGetUniformLocation(reduce_.id(), "uFinerSize")),
      coarserOffset_(glGetUniformLocation(reduce_.id(), "uCoarserOffset")), coarserSize_(glGetUniformLocation(reduce_.id(), "uCoarserSize")) {}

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
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 9, buffer_.id());
    glProgramUniform2i(init_.id(), depthSize_, width, height);
    glProgramUniform2i(init_.id(), levelSize_, sizes_[0].x, sizes_[0].y);
    glUseProgram(init_.id());
    glBindTextureUnit(0, depthTexture);
    glDispatchCompute(groups(sizes_[0].x), groups(sizes_[0].y), 1);
    glUseProgram(reduce_.id());
    for (std::size_t level = 1; level < sizes_.size(); ++level) {
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        glProgramUniform1i(reduce_.id(), finerOffset_, offsets_[level - 1]);
        glProgramUniform2i(reduce_.id(), finerSize_, sizes_[level - 1].x, sizes_[level - 1].y);
        glProgramUniform1i(reduce_.id(), coarserOffset_, offsets_[level]);
        glProgramUniform2i(reduce_.id(), coarserSize_, sizes_[level].x, sizes_[level].y);
        glDispatchCompute(groups(sizes_[level].x), groups(sizes_[level].y), 1);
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

} // namespace glyphcast
