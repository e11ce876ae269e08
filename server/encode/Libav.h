#pragma once

// What MovieWriter and VideoEncoder share of libavcodec (only where it is built in,
// GLYPHCAST_HAVE_MP4). Not for other users.

#ifdef GLYPHCAST_HAVE_MP4
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavutil/error.h>
#include <libavutil/frame.h>
#include <libswscale/swscale.h>
}

#include <string>

namespace glyphcast::encode::detail {

// libav's words for an error code.
inline std::string avError(int code) {
    char text[AV_ERROR_MAX_STRING_SIZE] = {};
    av_strerror(code, text, sizeof text);
    return text;
}

// libx264 by name (the movies' and the stream's encoder), else any H.264 encoder, else null.
inline const AVCodec* h264Encoder() {
    if (const AVCodec* c = avcodec_find_encoder_by_name("libx264")) return c;
    return avcodec_find_encoder(AV_CODEC_ID_H264);
}

// A codec's context, a frame and a packet for it, and a colour conversion, freed together.
struct CodecState {
    AVCodecContext* codec = nullptr;
    AVFrame* frame = nullptr;
    AVPacket* packet = nullptr;
    SwsContext* scale = nullptr;
    CodecState() = default;
    CodecState(const CodecState&) = delete;
    CodecState& operator=(const CodecState&) = delete;
    ~CodecState() {
        sws_freeContext(scale);
        av_packet_free(&packet);
        av_frame_free(&frame);
        avcodec_free_context(&codec);
    }
};

} // namespace glyphcast::encode::detail
#endif
