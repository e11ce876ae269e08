#pragma once

#include "renderer/gl/GBuffer.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/GlyphList.h"

#include <cstddef>
#include <cstdint>
#include <initializer_list>

namespace glyphcast::gl {

// Last frame's pixel owners, kept two ways: as a glyph list (the occluders, drawn first in the
// next frame as its pre-pass, at their exact depth and into the full G-buffer, so they are
// part of the image) and as a bitset by particle index (so the culling pass skips them rather
// than draw them twice). Any set of current glyphs at their exact depth is a valid occluder set
// (the frame's depth at a pixel is never farther than any sphere's there); the owners are the
// smallest that cover everything visible. The bitset always equals the list. Render thread only.
// The owner bitset of one view (one bit a particle); OccluderUpdate keeps it equal to the
// view's occluder list.
struct OwnerBits {
    gl::Buffer bits;
    std::uint64_t particles = 0;
    std::size_t gpuBytes() const { return static_cast<std::size_t>((particles + 31) / 32 * 4); }
};

class OccluderUpdate {
public:
    OccluderUpdate();  // throws GlError

    // Forgets every owner (a new scene of `particles`, or settings that change glyph colours).
    void reset(OwnerBits& owners, std::uint64_t particles);
    // Marks the glyphs of `list` (its first `count`) as owners: a freshly seeded occluder list.
    void mark(OwnerBits& owners, const GlyphList& list, std::size_t count);

    // After a frame: replaces `occluders` (holding `occluderCount` glyphs) with the glyphs of the
    // `drawn` lists that own a pixel of `gbuffer`, via `spare` (swapped in). With `runnersUp`, the
    // glyphs of `drawn` that own none are appended there, as many as it holds (the rest are left out).
    // At most `maxOccluders` are kept (a glyph a pixel of `gbuffer` when the lists share no
    // particle, as the frame's are; 0: as many as `drawn` holds). Returns the new counts.
    struct Drawn {
        const GlyphList* list;
        std::size_t count;
    };
    struct Counts {
        std::size_t occluders = 0, runnersUp = 0;
        bool overflowed = false;  // more owners than maxOccluders: the list and the bitset differ
    };
    Counts run(OwnerBits& owners, const GBuffer& gbuffer, std::initializer_list<Drawn> drawn, GlyphList& occluders, std::size_t occluderCount,
               GlyphList& spare, GlyphList* runnersUp = nullptr, std::size_t maxOccluders = 0);

private:
    void setBits(OwnerBits& owners, const GlyphList& list, std::size_t count, bool set);
    gl::Program owners_, compact_, bitsProgram_;
    GLint count_, first_, capacity_, runnersUp_, runnersUpCapacity_, bitsCount_, bitsFirst_, bitsSet_;
};

} // namespace glyphcast::gl