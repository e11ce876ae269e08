#include "server/encode/VideoEncoder.h"

#include "server/encode/Libav.h"

#ifdef GLYPHCAST_HAVE_LIBYUV
#include <libyuv/convert_from_argb.h>
#endif

#ifdef GLYPHCAST_HAVE_MP4
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}
#endif

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <cstdio>
#include <mutex>
#include <thread>

namespace glyphcast::encode {

bool detail::haveLibyuv() {
#ifdef GLYPHCAST_HAVE_LIBYUV
    return true;
#else
    return false;
#endif
}

// Fixed point with 16 fraction bits (JFIF's matrix); chroma from each 2 x 2 block's sums
// (18 fraction bits), centred as JPEG's.
void detail::rgbaToJ420(const std::uint8_t* rgba, int width, int height, std::uint8_t* yPlane, int yStride, std::uint8_t* uPlane, int uStride,
                        std::uint8_t* vPlane, int vStride, int w, int h, bool portable) {
    const std::size_t stride = static_cast<std::size_t>(width) * 4;
#ifdef GLYPHCAST_HAVE_LIBYUV
    if (!portable) {
        // libyuv's "ABGR" is R, G, B, A in memory: ours. It fills width x height of luma and
        // the chroma of every (odd-edged) 2 x 2 block; the padding repeats the last luma.
        libyuv::ABGRToJ420(rgba, static_cast<int>(stride), yPlane, yStride, uPlane, uStride, vPlane, vStride, width, height);
        for (int y = 0; y < height && w > width; ++y) yPlane[static_cast<std::ptrdiff_t>(y) * yStride + width] = yPlane[static_cast<std::ptrdiff_t>(y) * yStride + width - 1];
        if (h > height) std::memcpy(yPlane + static_cast<std::ptrdiff_t>(height) * yStride, yPlane + static_cast<std::ptrdiff_t>(height - 1) * yStride, static_cast<std::size_t>(w));
        return;
    }
#endif
    (void)portable;
    auto pixel = [&](int x, int y) { return rgba + static_cast<std::size_t>(std::min(y, height - 1)) * stride + static_cast<std::size_t>(std::min(x, width - 1)) * 4; };
    for (int y = 0; y < h; y += 2) {
        std::uint8_t* y0 = yPlane + static_cast<std::ptrdiff_t>(y) * yStride;
        std::uint8_t* y1 = y0 + yStride;
        std::uint8_t* cb = uPlane + static_cast<std::ptrdiff_t>(y / 2) * uStride;
        std::uint8_t* cr = vPlane + static_cast<std::ptrdiff_t>(y / 2) * vStride;
        for (int x = 0; x < w; x += 2) {
            const std::uint8_t* p[4] = {pixel(x, y), pixel(x + 1, y), pixel(x, y + 1), pixel(x + 1, y + 1)};
            std::uint8_t* ys[4] = {y0 + x, y0 + x + 1, y1 + x, y1 + x + 1};
            int r = 0, g = 0, b = 0;
            for (int k = 0; k < 4; ++k) {
                *ys[k] = static_cast<std::uint8_t>((19595 * p[k][0] + 38470 * p[k][1] + 7471 * p[k][2] + 32768) >> 16);
                r += p[k][0];
                g += p[k][1];
                b += p[k][2];
            }
            cb[x / 2] = static_cast<std::uint8_t>(std::clamp((-11059 * r - 21709 * g + 32768 * b + (128 << 18) + (1 << 17)) >> 18, 0, 255));
            cr[x / 2] = static_cast<std::uint8_t>(std::clamp((32768 * r - 27439 * g - 5329 * b + (128 << 18) + (1 << 17)) >> 18, 0, 255));
        }
    }
}

std::string h264CodecString(const std::vector<std::uint8_t>& packet) {
    // The first NAL unit of type 7 (SPS): profile_idc, the constraint flags, level_idc.
    for (std::size_t i = 0; i + 7 < packet.size(); ++i) {
        if (packet[i] == 0 && packet[i + 1] == 0 && packet[i + 2] == 1 && (packet[i + 3] & 0x1f) == 7) {
            char text[16];
            std::snprintf(text, sizeof text, "avc1.%02X%02X%02X", packet[i + 4], packet[i + 5], packet[i + 6]);
            return text;
        }
    }
    return "";
}

#ifdef GLYPHCAST_HAVE_MP4

namespace {

using detail::avError;

// libx264 alone: the stream's low-latency settings are its own options.
const AVCodec* h264Encoder() { return avcodec_find_encoder_by_name("libx264"); }


// libx264 reports each encoder's statistics when it closes, at libav's info level: a server
// with many viewers keeps its log for what matters.
void quietLibav() {
    static std::once_flag once;
    std::call_once(once, [] {
        if (av_log_get_level() > AV_LOG_ERROR) av_log_set_level(AV_LOG_ERROR);
    });
}

// The budget as x264's VBV: a cap of `kbps` over a buffer of four frames' share (at the frame
// rate x264 was told), so a key frame may take a few frames' share and the average still holds
// within a few frames: a larger buffer lets a slow stream run over its budget for dozens of
// frames, seconds on a slow link. No budget: a cap no link reaches, so the VBV is on from the
// start and a later budget reconfigures it in place.
constexpr int kNoBudgetKbps = 200000;
constexpr int kBufferFrames = 4;
void setBudget(AVCodecContext* c, int kbps) {
    const std::int64_t cap = kbps > 0 ? kbps : kNoBudgetKbps;
    c->rc_max_rate = cap * 1000;
    c->rc_buffer_size = static_cast<int>(cap * 1000 * kBufferFrames / VideoEncoder::kPaceFps);
}

// BT.601 both ways, each side in full range (1) or limited (0); RGB is always full.
void setRanges(SwsContext* scale, int sourceRange, int destinationRange) {
    const int* bt601 = sws_getCoefficients(SWS_CS_ITU601);
    sws_setColorspaceDetails(scale, bt601, sourceRange, bt601, destinationRange, 0, 1 << 16, 1 << 16);
}

void rgbaToYuv420(const std::uint8_t* rgba, int width, int height, AVFrame* out) {
    detail::rgbaToJ420(rgba, width, height, out->data[0], out->linesize[0], out->data[1], out->linesize[1], out->data[2], out->linesize[2], out->width,
                       out->height);
}

} // namespace

bool videoAvailable() { return h264Encoder() != nullptr && avcodec_find_decoder(AV_CODEC_ID_H264) != nullptr; }

struct VideoEncoder::Impl : detail::CodecState {
    Clock::time_point start{}, last{};
    std::int64_t lastPts = -1;
    int refs = 1;
    double intervalMs = 0;  // between frames, smoothed
    int appliedKbps = -1;   // the VBV cap x264 was last given (0: none)
};

VideoEncoder::VideoEncoder(int width, int height, const VideoOptions& options) : impl_(std::make_unique<Impl>()), width_(width), height_(height) {
    if (width < 1 || height < 1 || width > 8192 || height > 8192) throw VideoError("a video picture must be 1..8192 pixels a side");
    const AVCodec* encoder = h264Encoder();
    if (!encoder) throw VideoError("this libavcodec has no H.264 encoder (libx264)");
    quietLibav();
    Impl& m = *impl_;
    const int w = (width + 1) & ~1, h = (height + 1) & ~1;
    m.codec = avcodec_alloc_context3(encoder);
    m.frame = av_frame_alloc();
    m.packet = av_packet_alloc();
    if (!m.codec || !m.frame || !m.packet) throw VideoError("H.264 encoder: out of memory");
    m.codec->width = w;
    m.codec->height = h;
    m.codec->pix_fmt = AV_PIX_FMT_YUV420P;
    m.codec->time_base = AVRational{1, 1000};  // milliseconds: frames come when a viewer asks
    m.codec->framerate = AVRational{kPaceFps, 1};  // the rate control's frame rate (see pace())
    m.codec->gop_size = 600;                   // a key frame at least every 600 frames, else when asked
    m.codec->max_b_frames = 0;
    m.codec->thread_count = options.threads > 0 ? options.threads : static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 4u));
    // BT.601 in full range, as JPEG codes its colours: rendered frames use all 256 levels
    // (limited range would round them to 220 and cost a PSNR of ~0.5 dB before any coding).
    // Tagged, so the browser converts back with the same matrix and range.
    m.codec->colorspace = AVCOL_SPC_SMPTE170M;
    m.codec->color_primaries = AVCOL_PRI_SMPTE170M;
    m.codec->color_trc = AVCOL_TRC_SMPTE170M;
    m.codec->color_range = AVCOL_RANGE_JPEG;
    maxKbps_ = std::max(0, options.maxKbps);
    m.appliedKbps = maxKbps_;
    setBudget(m.codec, maxKbps_);
    av_opt_set(m.codec->priv_data, "preset", options.preset.c_str(), 0);
    av_opt_set(m.codec->priv_data, "tune", "zerolatency", 0);
    av_opt_set(m.codec->priv_data, "crf", std::to_string(std::clamp(options.crf, 0, 51)).c_str(), 0);
    av_opt_set(m.codec->priv_data, "forced-idr", "1", 0);
    // Every key frame carries its parameter sets (repeat-headers, x264's default without
    // global headers); no access unit delimiters; key frames only when asked (or every
    // gop_size), not where x264 sees a scene cut: a big change costs a big delta frame, not a
    // key frame the budget did not plan for.
    av_opt_set(m.codec->priv_data, "x264-params", "repeat-headers=1:aud=0:scenecut=0", 0);
    const int rc = avcodec_open2(m.codec, encoder, nullptr);
    if (rc < 0) throw VideoError("H.264 encoder: " + avError(rc));
    m.frame->format = AV_PIX_FMT_YUV420P;
    m.frame->width = w;
    m.frame->height = h;
    if (av_frame_get_buffer(m.frame, 0) < 0) throw VideoError("H.264 encoder: out of memory");
    m.refs = options.preset == "ultrafast" || options.preset == "superfast" || options.preset == "veryfast" ? 1 : 3;
}

VideoEncoder::~VideoEncoder() = default;

void VideoEncoder::setMaxKbps(int kbps) { maxKbps_ = std::max(0, kbps); }

// x264's VBV fills frame by frame at the frame rate it was told (kPaceFps), not by the frames'
// times; frames come when a viewer asks, anywhere from 1 to 60 a second. A budget of B kbit/s
// at the pace they come (one every intervalMs) is B * intervalMs / 1000 kbit a frame, which is
// what a cap of B * intervalMs * kPaceFps / 1000 gives. Reconfigured in place (libx264 applies
// it before the next frame) when it moved by more than 5%.
void VideoEncoder::pace(Clock::time_point at) {
    Impl& m = *impl_;
    if (frames_ > 0) {
        const double ms = std::max(1.0, std::chrono::duration<double, std::milli>(at - m.last).count());
        m.intervalMs = m.intervalMs > 0 ? 0.75 * m.intervalMs + 0.25 * ms : ms;
    }
    m.last = at;
    const double frames = m.intervalMs > 0 ? std::clamp(m.intervalMs * kPaceFps / 1000.0, 0.05, 100.0) : 1.0;
    const int cap = maxKbps_ > 0 ? std::max(1, static_cast<int>(std::lround(maxKbps_ * frames))) : 0;
    if (cap == m.appliedKbps) return;
    if (m.appliedKbps > 0 && cap > 0 && std::abs(cap - m.appliedKbps) <= m.appliedKbps / 20) return;
    m.appliedKbps = cap;
    setBudget(m.codec, cap);
}

VideoPacket VideoEncoder::encode(const view::Image& image, Clock::time_point at, bool key) {
    Impl& m = *impl_;
    if (image.width != width_ || image.height != height_ || image.rgba.size() != static_cast<std::size_t>(width_) * height_ * 4)
        throw VideoError("a " + std::to_string(image.width) + "x" + std::to_string(image.height) + " picture for a " + std::to_string(width_) + "x" +
                         std::to_string(height_) + " video");
    const auto t0 = Clock::now();
    int rc = av_frame_make_writable(m.frame);
    if (rc < 0) throw VideoError("H.264 encoder: " + avError(rc));
    rgbaToYuv420(image.rgba.data(), width_, height_, m.frame);
    if (frames_ == 0) m.start = at;
    pace(at);
    // Milliseconds since the first frame, strictly increasing (two frames in one millisecond).
    std::int64_t pts = std::chrono::duration_cast<std::chrono::milliseconds>(at - m.start).count();
    pts = std::max(pts, m.lastPts + 1);
    m.lastPts = pts;
    m.frame->pts = pts;
    m.frame->pict_type = key || frames_ == 0 ? AV_PICTURE_TYPE_I : AV_PICTURE_TYPE_NONE;
    rc = avcodec_send_frame(m.codec, m.frame);
    if (rc < 0) throw VideoError("H.264 encoder: " + avError(rc));
    VideoPacket out;
    // Zero latency: the picture comes straight back out.
    while ((rc = avcodec_receive_packet(m.codec, m.packet)) == 0) {
        out.bytes.insert(out.bytes.end(), m.packet->data, m.packet->data + m.packet->size);
        out.key = out.key || (m.packet->flags & AV_PKT_FLAG_KEY);
        av_packet_unref(m.packet);
    }
    if (rc != AVERROR(EAGAIN)) throw VideoError("H.264 encoder: " + avError(rc));
    if (out.bytes.empty()) throw VideoError("H.264 encoder held a picture back (it must not: zero latency)");
    ++frames_;
    out.encodeMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return out;
}

std::uint64_t VideoEncoder::memoryBytes() const {
    // x264's pictures are padded 32 pixels a side and kept with three half-pixel planes of
    // luma beside the YUV: about 5.5 bytes a padded pixel; it holds its references, the one
    // it encodes, the one it rebuilds and one spare. Then our converted input.
    const Impl& m = *impl_;
    const std::uint64_t padded = static_cast<std::uint64_t>(m.codec->width + 64) * (m.codec->height + 64);
    const std::uint64_t x264 = padded * 11 / 2 * static_cast<std::uint64_t>(m.refs + 3);
    const std::uint64_t input = static_cast<std::uint64_t>(m.codec->width) * m.codec->height * 3 / 2;
    return x264 + input;
}

struct VideoDecoder::Impl : detail::CodecState {};

VideoDecoder::VideoDecoder() : impl_(std::make_unique<Impl>()) {
    const AVCodec* decoder = avcodec_find_decoder(AV_CODEC_ID_H264);
    if (!decoder) throw VideoError("this libavcodec has no H.264 decoder");
    Impl& m = *impl_;
    m.codec = avcodec_alloc_context3(decoder);
    m.frame = av_frame_alloc();
    m.packet = av_packet_alloc();
    if (!m.codec || !m.frame || !m.packet) throw VideoError("H.264 decoder: out of memory");
    m.codec->thread_count = 1;  // one picture in, the same picture out
    m.codec->flags |= AV_CODEC_FLAG_LOW_DELAY;
    m.codec->flags2 |= AV_CODEC_FLAG2_SHOW_ALL;  // don't wait for a key frame that never comes: fail below instead
    m.codec->err_recognition = AV_EF_EXPLODE;
    const int rc = avcodec_open2(m.codec, decoder, nullptr);
    if (rc < 0) throw VideoError("H.264 decoder: " + avError(rc));
}

VideoDecoder::~VideoDecoder() = default;

view::Image VideoDecoder::decode(const std::vector<std::uint8_t>& bytes, int width, int height) {
    Impl& m = *impl_;
    if (av_new_packet(m.packet, static_cast<int>(bytes.size())) < 0) throw VideoError("H.264 decoder: out of memory");
    std::memcpy(m.packet->data, bytes.data(), bytes.size());
    int rc = avcodec_send_packet(m.codec, m.packet);
    av_packet_unref(m.packet);
    if (rc < 0) throw VideoError("H.264 decoder: " + avError(rc));
    rc = avcodec_receive_frame(m.codec, m.frame);
    if (rc < 0) throw VideoError("H.264 decoder gave no picture: " + avError(rc));
    if (m.frame->decode_error_flags || (m.frame->flags & AV_FRAME_FLAG_CORRUPT)) throw VideoError("H.264 decoder: a corrupt picture");
    if (m.frame->width < width || m.frame->height < height) throw VideoError("H.264 decoder: a picture smaller than its frame");
    view::Image out;
    out.width = width;
    out.height = height;
    out.rgba.resize(static_cast<std::size_t>(width) * height * 4);
    m.scale = sws_getCachedContext(m.scale, m.frame->width, m.frame->height, static_cast<AVPixelFormat>(m.frame->format), m.frame->width, m.frame->height,
                                   AV_PIX_FMT_RGBA, SWS_BILINEAR, nullptr, nullptr, nullptr);
    if (!m.scale) throw VideoError("H.264 decoder: no YUV to RGBA conversion");
    setRanges(m.scale, m.frame->color_range == AVCOL_RANGE_JPEG ? 1 : 0, 1);
    std::vector<std::uint8_t> full(static_cast<std::size_t>(m.frame->width) * m.frame->height * 4);
    std::uint8_t* rows[1] = {full.data()};
    const int strides[1] = {m.frame->width * 4};
    sws_scale(m.scale, m.frame->data, m.frame->linesize, 0, m.frame->height, rows, strides);
    for (int y = 0; y < height; ++y)
        std::memcpy(out.rgba.data() + static_cast<std::size_t>(y) * width * 4, full.data() + static_cast<std::size_t>(y) * m.frame->width * 4,
                    static_cast<std::size_t>(width) * 4);
    av_frame_unref(m.frame);
    return out;
}

bool encoderAvailable(const std::string& name) { return avcodec_find_encoder_by_name(name.c_str()) != nullptr; }

struct CodecTrial::Impl {
    detail::CodecState encoder, decoder;
    SwsContext* toRgb = nullptr;
    std::int64_t pts = 0;
    ~Impl() { sws_freeContext(toRgb); }
};

CodecTrial::CodecTrial(const std::string& name, const std::vector<std::pair<std::string, std::string>>& options, int width, int height)
    : impl_(std::make_unique<Impl>()) {
    const AVCodec* codec = avcodec_find_encoder_by_name(name.c_str());
    if (!codec) throw VideoError("this libavcodec has no encoder " + name);
    quietLibav();
    ::setenv("SVT_LOG", "1", 0);  // SVT-AV1 prints its configuration unless told errors only
    Impl& m = *impl_;
    detail::CodecState& e = m.encoder;
    e.codec = avcodec_alloc_context3(codec);
    e.frame = av_frame_alloc();
    e.packet = av_packet_alloc();
    if (!e.codec || !e.frame || !e.packet) throw VideoError(name + ": out of memory");
    e.codec->width = width & ~1;
    e.codec->height = height & ~1;
    e.codec->pix_fmt = AV_PIX_FMT_YUV420P;
    e.codec->time_base = AVRational{1, 30};
    e.codec->framerate = AVRational{30, 1};
    e.codec->gop_size = 600;
    e.codec->max_b_frames = 0;
    e.codec->bit_rate = 0;  // constant quality where the options ask for it
    e.codec->thread_count = static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 4u));
    for (const auto& [key, value] : options)
        if (av_opt_set(e.codec->priv_data, key.c_str(), value.c_str(), 0) < 0) throw VideoError(name + " has no option " + key + "=" + value);
    int rc = avcodec_open2(e.codec, codec, nullptr);
    if (rc < 0) throw VideoError(name + ": " + avError(rc));
    e.frame->format = AV_PIX_FMT_YUV420P;
    e.frame->width = e.codec->width;
    e.frame->height = e.codec->height;
    if (av_frame_get_buffer(e.frame, 0) < 0) throw VideoError(name + ": out of memory");
    const AVCodec* decoderCodec = avcodec_find_decoder(e.codec->codec_id);
    if (!decoderCodec) throw VideoError("no decoder for " + name + "'s codec");
    detail::CodecState& d = m.decoder;
    d.codec = avcodec_alloc_context3(decoderCodec);
    d.frame = av_frame_alloc();
    if (!d.codec || !d.frame) throw VideoError(name + ": out of memory");
    d.codec->thread_count = 1;
    rc = avcodec_open2(d.codec, decoderCodec, nullptr);
    if (rc < 0) throw VideoError(name + "'s decoder: " + avError(rc));
}

CodecTrial::~CodecTrial() = default;

std::size_t CodecTrial::encode(const view::Image& image, std::vector<view::Image>& decoded) {
    Impl& m = *impl_;
    detail::CodecState& e = m.encoder;
    if (image.width < e.codec->width || image.height < e.codec->height) throw VideoError("a picture smaller than the trial's");
    av_frame_make_writable(e.frame);
    rgbaToYuv420(image.rgba.data(), image.width, image.height, e.frame);  // full range, as the stream's own
    e.frame->pts = m.pts++;
    int rc = avcodec_send_frame(e.codec, e.frame);
    if (rc < 0) throw VideoError(avError(rc));
    std::size_t bytes = 0;
    while (avcodec_receive_packet(e.codec, e.packet) == 0) {
        bytes += static_cast<std::size_t>(e.packet->size);
        avcodec_send_packet(m.decoder.codec, e.packet);
        av_packet_unref(e.packet);
        while (avcodec_receive_frame(m.decoder.codec, m.decoder.frame) == 0) {
            AVFrame* f = m.decoder.frame;
            m.toRgb = sws_getCachedContext(m.toRgb, f->width, f->height, static_cast<AVPixelFormat>(f->format), f->width, f->height, AV_PIX_FMT_RGBA,
                                           SWS_BILINEAR, nullptr, nullptr, nullptr);
            setRanges(m.toRgb, 1, 1);
            view::Image out;
            out.width = f->width;
            out.height = f->height;
            out.rgba.resize(static_cast<std::size_t>(f->width) * f->height * 4);
            std::uint8_t* outRows[1] = {out.rgba.data()};
            const int outStrides[1] = {f->width * 4};
            sws_scale(m.toRgb, f->data, f->linesize, 0, f->height, outRows, outStrides);
            decoded.push_back(std::move(out));
            av_frame_unref(f);
        }
    }
    return bytes;
}

#else

bool videoAvailable() { return false; }
bool encoderAvailable(const std::string&) { return false; }
struct CodecTrial::Impl {};
CodecTrial::CodecTrial(const std::string&, const std::vector<std::pair<std::string, std::string>>&, int, int) {
    throw VideoError("this glyphcast was built without video");
}
CodecTrial::~CodecTrial() = default;
std::size_t CodecTrial::encode(const view::Image&, std::vector<view::Image>&) { return 0; }
struct VideoEncoder::Impl {};
VideoEncoder::VideoEncoder(int, int, const VideoOptions&) {
    throw VideoError("this glyphcast was built without video (libavcodec and libswscale: deploy/install-deps.sh)");
}
VideoEncoder::~VideoEncoder() = default;
void VideoEncoder::setMaxKbps(int) {}
VideoPacket VideoEncoder::encode(const view::Image&, Clock::time_point, bool) { return {}; }
std::uint64_t VideoEncoder::memoryBytes() const { return 0; }
struct VideoDecoder::Impl {};
VideoDecoder::VideoDecoder() { throw VideoError("this glyphcast was built without video"); }
VideoDecoder::~VideoDecoder() = default;
view::Image VideoDecoder::decode(const std::vector<std::uint8_t>&, int, int) { return {}; }

#endif

} // namespace glyphcast::encode
