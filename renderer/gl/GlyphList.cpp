#include "renderer/gl/GlyphList.h"

#include <algorithm>

namespace glyphcast::gl {

GlyphList::GlyphList() {
    const GlyphCommand empty{4, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    command_ = gl::makeBuffer(&empty, sizeof empty, GL_DYNAMIC_STORAGE_BIT);
    reserve(1024);
}

void GlyphList::reserve(std::size_t glyphs) {
    if (glyphs <= capacity_) return;
    capacity_ = std::max(glyphs, capacity_ + capacity_ / 2);
    glyphs_ = gl::makeBuffer(nullptr, static_cast<GLsizeiptr>(capacity_ * kGlyphBytes));
}

void GlyphList::reset() {
    const GlyphCommand empty{4, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    glNamedBufferSubData(command_.id(), 0, sizeof empty, &empty);
}

GlyphCommand GlyphList::readCommand() const {
    GlyphCommand c{};
    glGetNamedBufferSubData(command_.id(), 0, sizeof c, &c);
    return c;
}

std::vector<std::uint32_t> GlyphList::readIndices(std::size_t count) const {
    count = std::min(count, capacity_);
    std::vector<std::uint32_t> words(count * kGlyphWords), indices(count);
    if (count) glGetNamedBufferSubData(glyphs_.id(), 0, static_cast<GLsizeiptr>(words.size() * 4), words.data());
    for (std::size_t i = 0; i < count; ++i) indices[i] = words[i * kGlyphWords + 5];
    return indices;
}

} // namespace glyphcast::gl