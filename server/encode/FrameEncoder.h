#pragma once

#include "renderer/view/Image.h"
#include "server/encode/ImageFile.h"

#include <cstdint>
#include <span>
#include <vector>

namespace glyphcast::encode {

// Encodes frames to memory: JPEG with TurboJPEG (the fast path while the camera moves) and
// lossless PNG through OpenImageIO (stills). Holds a TurboJPEG handle: one encoder per thread.
// Errors throw ImageWriteError.
class FrameEncoder {
public:
    FrameEncoder();
    ~FrameEncoder();
    FrameEncoder(const FrameEncoder&) = delete;
    FrameEncoder& operator=(const FrameEncoder&) = delete;

    // quality 1..100; chroma 4:2:0 unless fullChroma (4:4:4: sharper edges, ~2x the size).
    std::vector<std::uint8_t> jpeg(const view::Image& image, int quality, bool fullChroma = false);
    // zlib level 0..9; level 1 is ~2x faster than 6 for ~10% more bytes on rendered frames.
    std::vector<std::uint8_t> png(const view::Image& image, int level = 1);

private:
    void* tj_ = nullptr;  // tjhandle
};

} // namespace glyphcast::encode