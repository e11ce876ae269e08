#include "server/service/FrameMessage.h"

#include "server/encode/FrameEncoder.h"

#include <chrono>

namespace glyphcast::service {

EncodedImage encodeFrame(encode::FrameEncoder& encoder, const view::Image& image, protocol::FrameKind kind, const FrameEncoding& encoding) {
    const auto t0 = std::chrono::steady_clock::now();
    EncodedImage out;
    const bool still = kind == protocol::FrameKind::Still;
    if (still && encoding.stillFormat == protocol::ImageFormat::Png) {
        out.bytes = encoder.png(image, 1);
        out.codec = protocol::Codec::Png;
    } else {
        out.bytes = encoder.jpeg(image, still ? encoding.stillQuality : encoding.interactiveQuality, still);
        out.codec = protocol::Codec::Jpeg;
    }
    out.encodeMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

std::shared_ptr<std::string> frameMessage(protocol::FrameHeader header, const EncodedImage& image) {
    header.codec = image.codec;
    header.keyFrame = image.keyFrame;
    header.payloadBytes = static_cast<std::uint32_t>(image.bytes.size());
    const auto headerBytes = protocol::encodeFrameHeader(header);
    auto message = std::make_shared<std::string>();
    message->reserve(headerBytes.size() + image.bytes.size());
    message->append(reinterpret_cast<const char*>(headerBytes.data()), headerBytes.size());
    message->append(reinterpret_cast<const char*>(image.bytes.data()), image.bytes.size());
    return message;
}

} // namespace glyphcast::service