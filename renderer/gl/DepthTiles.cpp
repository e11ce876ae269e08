#include "renderer/gl/DepthTiles.h"

#include "renderer/gl/ShaderProgram.h"

namespace glyphcast::gl {

DepthTiles::DepthTiles()
    : reduce_(gl::buildProgram({"depth_tiles.comp"})), take_(gl::buildProgram({"fullscreen.vert", "depth_take.frag"})),
      reduceTile_(glGetUniformLocation(reduce_.id(), "uTile")), reduceTiles_(glGetUniformLocation(reduce_.id(), "uTiles")),
      takeTile_(glGetUniformLocation(take_.id(), "uTile")), vao_(gl::VertexArray::create()) {}

std::vector<float> DepthTiles::reduce(const GBuffer& target, int tile) {
    const int tw = across(target.width(), tile), th = across(target.height(), tile);
    const std::size_t n = static_cast<std::size_t>(tw) * static_cast<std::size_t>(th);
    if (n > capacity_) {
        buffer_ = gl::makeBuffer(nullptr, static_cast<GLsizeiptr>(n * sizeof(float)));
        capacity_ = n;
    }
    glMemoryBarrier(GL_FRAMEBUFFER_BARRIER_BIT | GL_TEXTURE_FETCH_BARRIER_BIT);
    glBindTextureUnit(0, target.depth());
    glBindTextureUnit(1, target.ids());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, buffer_.id());
    glProgramUniform1i(reduce_.id(), reduceTile_, tile);
    glProgramUniform2i(reduce_.id(), reduceTiles_, tw, th);
    glUseProgram(reduce_.id());
    glDispatchCompute(static_cast<GLuint>((tw + 7) / 8), static_cast<GLuint>((th + 7) / 8), 1);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    std::vector<float> tiles(n);
    glGetNamedBufferSubData(buffer_.id(), 0, static_cast<GLsizeiptr>(n * sizeof(float)), tiles.data());
    return tiles;
}

void DepthTiles::take(GBuffer& target, const std::vector<float>& tiles, int tile) {
    const int tw = across(target.width(), tile), th = across(target.height(), tile);
    if (tiles.size() != static_cast<std::size_t>(tw) * static_cast<std::size_t>(th)) return;
    if (tw != sharedWidth_ || th != sharedHeight_) {
        shared_ = gl::Texture2D::create();
        glTextureStorage2D(shared_.id(), 1, GL_R32F, tw, th);
        glTextureParameteri(shared_.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTextureParameteri(shared_.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        sharedWidth_ = tw;
        sharedHeight_ = th;
    }
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage2D(shared_.id(), 0, 0, 0, tw, th, GL_RED, GL_FLOAT, tiles.data());
    target.bindForGlyphs(false);
    glBindTextureUnit(0, shared_.id());
    glProgramUniform1i(take_.id(), takeTile_, tile);
    glUseProgram(take_.id());
    glEnable(GL_DEPTH_TEST);
    glDepthMask(GL_TRUE);
    glDepthFunc(GL_GREATER);  // reversed depth: only where the shared tile is nearer
    glBindVertexArray(vao_.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glMemoryBarrier(GL_FRAMEBUFFER_BARRIER_BIT | GL_TEXTURE_FETCH_BARRIER_BIT);
}

} // namespace glyphcast::gl
