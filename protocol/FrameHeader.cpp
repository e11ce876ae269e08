#include "protocol/FrameHeader.h"

#include <bit>
#include <cstring>

namespace glyphcast::protocol {
namespace {

static_assert(std::endian::native == std::endian::little, "the frame header is written as little-endian memory");

template <class T>
void put(std::uint8_t* at, T v) { std::memcpy(at, &v, sizeof v); }
template <class T>
T get(const std::uint8_t* at) {
    T v;
    std::memcpy(&v, at, sizeof v);
    return v;
}

} // namespace

std::array<std::uint8_t, FrameHeader::kBytes> encodeFrameHeader(const FrameHeader& h) {
    std::array<std::uint8_t, FrameHeader::kBytes> out{};
    std::uint8_t* p = out.data();
    put(p + 0, FrameHeader::kMagic);
    put(p + 4, FrameHeader::kVersion);
    put(p + 6, static_cast<std::uint16_t>(FrameHeader::kBytes));
    put(p + 8, h.frameId);
    put(p + 16, h.cameraSeq);
    put(p + 24, h.width);
    put(p + 28, h.height);
    p[32] = static_cast<std::uint8_t>(h.codec);
    p[33] = static_cast<std::uint8_t>(h.kind);
    put(p + 34, static_cast<std::uint16_t>((h.keyFrame ? FrameHeader::kKeyFrame : 0) | (h.reducedScale ? FrameHeader::kReducedScale : 0) |
                                            (h.splats ? FrameHeader::kSplats : 0) | (h.quantized ? FrameHeader::kQuantized : 0)));
    put(p + 36, h.renderMs);
    put(p + 40, h.encodeMs);
    put(p + 44, h.payloadBytes);
    return out;
}

std::optional<FrameHeader> decodeFrameHeader(std::span<const std::uint8_t> m, std::string* error) {
    auto fail = [&](const char* why) -> std::optional<FrameHeader> {
        if (error) *error = why;
        return std::nullopt;
    };
    if (m.size() < FrameHeader::kBytes) return fail("frame message shorter than its header");
    const std::uint8_t* p = m.data();
    if (get<std::uint32_t>(p) != FrameHeader::kMagic) return fail("frame magic is not GCF1");
    if (get<std::uint16_t>(p + 4) != FrameHeader::kVersion) return fail("unknown frame header version");
    if (get<std::uint16_t>(p + 6) != FrameHeader::kBytes) return fail("unexpected frame header size");
    FrameHeader h;
    h.frameId = get<std::uint64_t>(p + 8);
    h.cameraSeq = get<std::uint64_t>(p + 16);
    h.width = get<std::uint32_t>(p + 24);
    h.height = get<std::uint32_t>(p + 28);
    if (p[32] < 1 || p[32] > 3) return fail("unknown codec");
    if (p[33] > 1) return fail("unknown frame kind");
    h.codec = static_cast<Codec>(p[32]);
    h.kind = static_cast<FrameKind>(p[33]);
    const std::uint16_t flags = get<std::uint16_t>(p + 34);
    if (flags & ~FrameHeader::kKnownFlags) return fail("unknown frame flags");
    h.keyFrame = flags & FrameHeader::kKeyFrame;
    h.reducedScale = flags & FrameHeader::kReducedScale;
    h.splats = flags & FrameHeader::kSplats;
    h.quantized = flags & FrameHeader::kQuantized;
    if (h.keyFrame && h.codec != Codec::H264) return fail("a key-frame flag on an image that is not video");
    h.renderMs = get<float>(p + 36);
    h.encodeMs = get<float>(p + 40);
    h.payloadBytes = get<std::uint32_t>(p + 44);
    if (h.width == 0 || h.height == 0) return fail("frame of zero size");
    if (m.size() - FrameHeader::kBytes != h.payloadBytes) return fail("payload length disagrees with the header");
    return h;
}

} // namespace glyphcast::protocol