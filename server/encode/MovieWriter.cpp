#include "server/encode/MovieWriter.h"

#include "server/encode/Libav.h"

#ifdef GLYPHCAST_HAVE_MP4
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}
#endif

#include <cmath>

namespace glyphcast::encode {

#ifdef GLYPHCAST_HAVE_MP4

namespace {

using detail::avError;
using detail::h264Encoder;


} // namespace

bool movieWriterAvailable() { return h264Encoder() != nullptr; }
std::string movieEncoderName() {
    const AVCodec* c = h264Encoder();
    return c ? c->name : "";
}

struct MovieWriter::Impl {
    std::filesystem::path path;
    AVFormatContext* format = nullptr;
    AVCodecContext* codec = nullptr;
    AVStream* stream = nullptr;
    AVFrame* frame = nullptr;
    AVPacket* packet = nullptr;
    SwsContext* scale = nullptr;
    int width = 0, height = 0;  // of the frames given
    bool headerWritten = false, finished = false;

    ~Impl() {
        sws_freeContext(scale);
        av_packet_free(&packet);
        av_frame_free(&frame);
        avcodec_free_context(&codec);
        if (format) {
            if (format->pb) avio_closep(&format->pb);
            avformat_free_context(format);
        }
        if (!finished) {
            std::error_code ec;
            std::filesystem::remove(path, ec);
        }
    }

    // Sends `f` (null: flush) and writes every packet the encoder has ready.
    void encode(AVFrame* f) {
        int rc = avcodec_send_frame(codec, f);
        if (rc < 0) throw MovieError("H.264 encoder: " + avError(rc));
        for (;;) {
            rc = avcodec_receive_packet(codec, packet);
            if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
            if (rc < 0) throw MovieError("H.264 encoder: " + avError(rc));
            av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
            packet->stream_index = stream->index;
            rc = av_interleaved_write_frame(format, packet);
            if (rc < 0) throw MovieError("MP4 writer: " + avError(rc));
        }
    }
};

MovieWriter::MovieWriter(const std::filesystem::path& path, int width, int height, double fps, int crf) : impl_(std::make_unique<Impl>()) {
    Impl& m = *impl_;
    m.path = path;
    m.width = width;
    m.height = height;
    const int w = width & ~1, h = height & ~1;
    if (w < 2 || h < 2) throw MovieError("a movie needs at least 2 x 2 pixels");
    if (!(fps > 0) || fps > 1000) throw MovieError("a movie's frame rate must be in (0, 1000]");
    const AVCodec* encoder = h264Encoder();
    if (!encoder) throw MovieError("this libavcodec has no H.264 encoder (libx264)");
    int rc = avformat_alloc_output_context2(&m.format, nullptr, "mp4", path.c_str());
    if (rc < 0 || !m.format) throw MovieError("MP4 writer: " + avError(rc));
    m.stream = avformat_new_stream(m.format, nullptr);
    m.codec = avcodec_alloc_context3(encoder);
    m.frame = av_frame_alloc();
    m.packet = av_packet_alloc();
    if (!m.stream || !m.codec || !m.frame || !m.packet) throw MovieError("MP4 writer: out of memory");
    // The rate as a fraction (24, 30000/1001 and 1/2 alike).
    const AVRational rate = av_d2q(fps, 100000);
    m.codec->width = w;
    m.codec->height = h;
    m.codec->pix_fmt = AV_PIX_FMT_YUV420P;
    m.codec->time_base = av_inv_q(rate);
    m.codec->framerate = rate;
    m.codec->gop_size = std::max(1, static_cast<int>(std::lround(fps)));  // a key frame a second: seeking stays quick
    if (m.format->oformat->flags & AVFMT_GLOBALHEADER) m.codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    av_opt_set(m.codec->priv_data, "preset", "veryfast", 0);
    av_opt_set(m.codec->priv_data, "crf", std::to_string(crf).c_str(), 0);
    rc = avcodec_open2(m.codec, encoder, nullptr);
    if (rc < 0) throw MovieError("H.264 encoder: " + avError(rc));
    rc = avcodec_parameters_from_context(m.stream->codecpar, m.codec);
    if (rc < 0) throw MovieError("MP4 writer: " + avError(rc));
    m.stream->time_base = m.codec->time_base;
    m.stream->avg_frame_rate = rate;
    rc = avio_open(&m.format->pb, path.c_str(), AVIO_FLAG_WRITE);
    if (rc < 0) throw MovieError("cannot write " + path.string() + ": " + avError(rc));
    AVDictionary* options = nullptr;
    av_dict_set(&options, "movflags", "+faststart", 0);
    rc = avformat_write_header(m.format, &options);
    av_dict_free(&options);
    if (rc < 0) throw MovieError("MP4 writer: " + avError(rc));
    m.headerWritten = true;
    m.frame->format = AV_PIX_FMT_YUV420P;
    m.frame->width = w;
    m.frame->height = h;
    rc = av_frame_get_buffer(m.frame, 0);
    if (rc < 0) throw MovieError("MP4 writer: " + avError(rc));
    // Full-range RGB to BT.601 limited-range YUV, as players assume for an untagged stream.
    m.scale = sws_getContext(w, h, AV_PIX_FMT_RGBA, w, h, AV_PIX_FMT_YUV420P, SWS_BICUBIC, nullptr, nullptr, nullptr);
    if (!m.scale) throw MovieError("MP4 writer: no RGBA to YUV 4:2:0 conversion");
}

MovieWriter::~MovieWriter() = default;

void MovieWriter::add(const view::Image& image) {
    Impl& m = *impl_;
    if (m.finished) throw MovieError("the movie is finished");
    if (image.width != m.width || image.height != m.height || image.rgba.size() != static_cast<std::size_t>(m.width) * m.height * 4)
        throw MovieError("a movie frame of " + std::to_string(image.width) + "x" + std::to_string(image.height) + " in a " + std::to_string(m.width) + "x" +
                         std::to_string(m.height) + " movie");
    int rc = av_frame_make_writable(m.frame);
    if (rc < 0) throw MovieError("MP4 writer: " + avError(rc));
    const std::uint8_t* rows[1] = {image.rgba.data()};
    const int strides[1] = {m.width * 4};
    sws_scale(m.scale, rows, strides, 0, m.codec->height, m.frame->data, m.frame->linesize);
    m.frame->pts = static_cast<std::int64_t>(frames_);
    m.encode(m.frame);
    ++frames_;
}

void MovieWriter::finish() {
    Impl& m = *impl_;
    if (m.finished) return;
    m.encode(nullptr);
    const int rc = av_write_trailer(m.format);
    if (rc < 0) throw MovieError("MP4 writer: " + avError(rc));
    avio_closep(&m.format->pb);
    m.finished = true;
}

DecodedMovie decodeMovie(const std::filesystem::path& path) {
    AVFormatContext* format = nullptr;
    int rc = avformat_open_input(&format, path.c_str(), nullptr, nullptr);
    if (rc < 0) throw MovieError("cannot open " + path.string() + ": " + avError(rc));
    struct Closer : detail::CodecState {
        explicit Closer(AVFormatContext** input) : f(input) {}
        AVFormatContext** f;
        ~Closer() { avformat_close_input(f); }
    } closer{&format};
    if ((rc = avformat_find_stream_info(format, nullptr)) < 0) throw MovieError(path.string() + ": " + avError(rc));
    const AVCodec* decoder = nullptr;
    const int stream = av_find_best_stream(format, AVMEDIA_TYPE_VIDEO, -1, -1, &decoder, 0);
    if (stream < 0 || !decoder) throw MovieError(path.string() + " holds no video this libavcodec decodes");
    closer.codec = avcodec_alloc_context3(decoder);
    avcodec_parameters_to_context(closer.codec, format->streams[stream]->codecpar);
    if ((rc = avcodec_open2(closer.codec, decoder, nullptr)) < 0) throw MovieError(path.string() + ": " + avError(rc));
    closer.frame = av_frame_alloc();
    closer.packet = av_packet_alloc();
    DecodedMovie out;
    auto drain = [&] {
        while (avcodec_receive_frame(closer.codec, closer.frame) == 0) {
            if (out.frames++ == 0) {
                out.width = closer.frame->width;
                out.height = closer.frame->height;
                out.first.width = out.width;
                out.first.height = out.height;
                out.first.rgba.resize(static_cast<std::size_t>(out.width) * out.height * 4);
                closer.scale = sws_getContext(out.width, out.height, static_cast<AVPixelFormat>(closer.frame->format), out.width, out.height, AV_PIX_FMT_RGBA,
                                              SWS_BICUBIC, nullptr, nullptr, nullptr);
                std::uint8_t* rows[1] = {out.first.rgba.data()};
                const int strides[1] = {out.width * 4};
                if (closer.scale) sws_scale(closer.scale, closer.frame->data, closer.frame->linesize, 0, out.height, rows, strides);
            }
        }
    };
    while (av_read_frame(format, closer.packet) >= 0) {
        if (closer.packet->stream_index == stream && avcodec_send_packet(closer.codec, closer.packet) == 0) drain();
        av_packet_unref(closer.packet);
    }
    avcodec_send_packet(closer.codec, nullptr);
    drain();
    return out;
}

#else

DecodedMovie decodeMovie(const std::filesystem::path&) { throw MovieError("this glyphcast was built without MP4"); }
bool movieWriterAvailable() { return false; }
std::string movieEncoderName() { return ""; }
struct MovieWriter::Impl {};
MovieWriter::MovieWriter(const std::filesystem::path&, int, int, double, int) {
    throw MovieError("this glyphcast was built without MP4 (libavformat, libavcodec and libswscale: deploy/install-deps.sh)");
}
MovieWriter::~MovieWriter() = default;
void MovieWriter::add(const view::Image&) {}
void MovieWriter::finish() {}

#endif

} // namespace glyphcast::encode
