#pragma once

// A rendered frame as it goes on the wire (docs/PROTOCOL.md): the image encoded for its kind
// (JPEG while interacting; PNG or high-quality JPEG once still), behind the binary frame header,
// and the stats text message that follows it.

#include "protocol/FrameHeader.h"
#include "protocol/Messages.h"
#include "renderer/view/Image.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace glyphcast::encode {
class FrameEncoder;
}

namespace glyphcast::service {

struct FrameEncoding {
    protocol::ImageFormat stillFormat = protocol::ImageFormat::Png;
    int stillQuality = 95;        // JPEG stills
    int interactiveQuality = 80;  // JPEG while interacting
};

struct EncodedImage {
    std::vector<std::uint8_t> bytes;
    protocol::Codec codec = protocol::Codec::Jpeg;
    bool keyFrame = false;  // video
    double encodeMs = 0;
};

// Interactive frames as JPEG 4:2:0 at the interactive quality; stills as PNG (zlib level 1) or
// JPEG 4:4:4 at the still quality.
EncodedImage encodeFrame(encode::FrameEncoder& encoder, const view::Image& image, protocol::FrameKind kind, const FrameEncoding& encoding);

// The binary message: `header` (its codec and payload size taken from `image`) then the bytes.
std::shared_ptr<std::string> frameMessage(protocol::FrameHeader header, const EncodedImage& image);

} // namespace glyphcast::service