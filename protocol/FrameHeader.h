#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace glyphcast::protocol {

// The fixed little-endian header in front of every binary frame message (docs/PROTOCOL.md):
//   0 u32 magic "GCF1"   4 u16 version   6 u16 header bytes (48)
//   8 u64 frame id      16 u64 camera sequence answered
//  24 u32 width         28 u32 height
//  32 u8 codec (1 JPEG, 2 PNG, 3 H.264)   33 u8 kind (0 interactive, 1 still)
//  34 u16 flags (bit 0: a video key frame; bits 1-3: what makes the picture differ from the
//      full-quality reference, below; the rest 0)
//  36 f32 render ms     40 f32 encode ms    44 u32 payload bytes
// followed by the encoded image: a JPEG or PNG file, or one H.264 picture as Annex-B NAL
// units (a key frame's with its parameter sets in front).
// Version 2 added the H.264 codec and the flags (version 1 had a zero there); version 3 the
// approximation flags.
enum class Codec : std::uint8_t { Jpeg = 1, Png = 2, H264 = 3 };
enum class FrameKind : std::uint8_t { Interactive = 0, Still = 1 };

struct FrameHeader {
    static constexpr std::uint32_t kMagic = 0x31464347;  // "GCF1" read as little-endian u32
    static constexpr std::uint16_t kVersion = 3;
    static constexpr std::uint16_t kKeyFrame = 1;  // flags
    static constexpr std::uint16_t kReducedScale = 2;
    static constexpr std::uint16_t kSplats = 4;
    static constexpr std::uint16_t kQuantized = 8;
    static constexpr std::uint16_t kKnownFlags = kKeyFrame | kReducedScale | kSplats | kQuantized;
    static constexpr std::size_t kBytes = 48;

    std::uint64_t frameId = 0;
    std::uint64_t cameraSeq = 0;
    std::uint32_t width = 0, height = 0;
    Codec codec = Codec::Jpeg;
    FrameKind kind = FrameKind::Interactive;
    bool keyFrame = false;  // video: this picture decodes alone (JPEG and PNG: always false)
    // What the picture gives up against the full-quality reference (docs/ACCURACY.md), besides
    // a lossy codec (JPEG, H.264: the codec says so): rendered below the viewport's resolution
    // and scaled up by the client; glyphs narrower than the splat threshold drawn as one-pixel
    // splats (set only where a splat shows); positions held as 16-bit offsets. None of them and
    // PNG: the picture is the reference's.
    bool reducedScale = false, splats = false, quantized = false;
    float renderMs = 0, encodeMs = 0;
    std::uint32_t payloadBytes = 0;
};

std::array<std::uint8_t, FrameHeader::kBytes> encodeFrameHeader(const FrameHeader& header);

// Decodes and checks a frame message (header and payload): nullopt with `error` set when the
// magic, version, sizes or codec are wrong or the payload length disagrees.
std::optional<FrameHeader> decodeFrameHeader(std::span<const std::uint8_t> message, std::string* error = nullptr);

} // namespace glyphcast::protocol