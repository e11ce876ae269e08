#pragma once

// The interactive frames of one viewer as a video stream (docs/PROTOCOL.md, "Video frames"):
// H.264 through Debian's libavcodec with libx264, tuned for latency (no B-frames, no
// look-ahead, one frame in, one frame out), Annex-B byte stream with the sequence and picture
// parameter sets in front of every key frame, so a decoder starts at any key frame with
// nothing else. Key frames come on the first frame and when asked (a resize, a decoder that
// lost its place); otherwise every frame refers to the one before.
// The rate follows a quality target (x264's constant rate factor) capped by a budget in
// kbit/s that may change between frames (x264's VBV, reconfigured in place: no key frame).
// Built only where CMake finds libavcodec (GLYPHCAST_HAVE_MP4); elsewhere videoAvailable()
// is false and the constructor throws.

#include "renderer/view/Image.h"

#include <chrono>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace glyphcast::encode {

class VideoError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Whether this build encodes (and decodes) H.264.
bool videoAvailable();

struct VideoOptions {
    // x264's constant rate factor: the quality while the budget allows. 21 gives JPEG q80's
    // PSNR on a rendered orbit (docs/BENCHMARKS.md, "Video stream").
    int crf = 21;
    int maxKbps = 0;       // the budget; 0: none (the quality target alone)
    std::string preset = "superfast";
    int threads = 0;       // 0: as many as the machine has, at most 4
};

struct VideoPacket {
    std::vector<std::uint8_t> bytes;  // Annex-B NAL units of one picture
    bool key = false;
    double encodeMs = 0;  // colour conversion included
};

class VideoEncoder {
public:
    using Clock = std::chrono::steady_clock;

    // Pictures of width x height (odd sizes are padded to even ones by repeating the last
    // column or row: 4:2:0 needs even; the decoder's picture is cropped back). Throws VideoError.
    VideoEncoder(int width, int height, const VideoOptions& options = {});
    ~VideoEncoder();
    VideoEncoder(const VideoEncoder&) = delete;
    VideoEncoder& operator=(const VideoEncoder&) = delete;

    // The next picture (RGBA8 rows top-down, of the encoder's size), timed `at` (the rate
    // control spends the budget by wall-clock time, not by frame count); `key`: a key frame.
    // Throws VideoError.
    VideoPacket encode(const view::Image& frame, Clock::time_point at, bool key = false);
    // A new budget (0: none), from the next frame on, without a key frame: kbit a second of
    // wall-clock time, at whatever pace frames come.
    void setMaxKbps(int kbps);
    static constexpr int kPaceFps = 30;
    int maxKbps() const { return maxKbps_; }
    int width() const { return width_; }
    int height() const { return height_; }
    std::uint64_t frames() const { return frames_; }
    // What this encoder holds: its pictures (x264's references and look-ahead, the converted
    // input) estimated from its size and settings. Counted in /api/stats.
    std::uint64_t memoryBytes() const;

private:
    void pace(Clock::time_point at);
    struct Impl;
    std::unique_ptr<Impl> impl_;
    int width_ = 0, height_ = 0;
    int maxKbps_ = 0;
    std::uint64_t frames_ = 0;
};

// A stream decoded back to RGBA (tests and benchmarks: the browser decodes with WebCodecs).
class VideoDecoder {
public:
    VideoDecoder();  // Throws VideoError.
    ~VideoDecoder();
    VideoDecoder(const VideoDecoder&) = delete;
    VideoDecoder& operator=(const VideoDecoder&) = delete;
    // One packet's picture, cropped to width x height. Throws VideoError when the packet does
    // not decode (a delta frame with no key frame before it, a corrupt one).
    view::Image decode(const std::vector<std::uint8_t>& packet, int width, int height);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Any libavcodec video encoder by name with its private options, 4:2:0 at 30 frames a second,
// and a decoder of its codec: for comparing codecs (glyphcast-bench accuracy's stream rows), not
// for serving. encode() gives one picture's bytes and appends the pictures the decoder gives
// back so far (an encoder that holds pictures back gives fewer, later). Throws VideoError.
class CodecTrial {
public:
    CodecTrial(const std::string& encoder, const std::vector<std::pair<std::string, std::string>>& options, int width, int height);
    ~CodecTrial();
    CodecTrial(const CodecTrial&) = delete;
    CodecTrial& operator=(const CodecTrial&) = delete;
    std::size_t encode(const view::Image& frame, std::vector<view::Image>& decoded);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};
bool encoderAvailable(const std::string& name);

namespace detail {
// RGBA8 (rows top-down, width x height) to full-range BT.601 YUV 4:2:0 planes of an even
// w x h >= it (the last column and row repeated into the padding), chroma from 2 x 2 means:
// through libyuv where it is built in, else (or `portable`) a plain loop. Tests compare the two.
void rgbaToJ420(const std::uint8_t* rgba, int width, int height, std::uint8_t* y, int yStride, std::uint8_t* u, int uStride, std::uint8_t* v, int vStride,
                int w, int h, bool portable = false);
bool haveLibyuv();
} // namespace detail

// The codec string WebCodecs wants ("avc1.42E01F") from a key frame's sequence parameter set;
// "" when the packet holds none.
std::string h264CodecString(const std::vector<std::uint8_t>& keyFrame);

} // namespace glyphcast::encode
