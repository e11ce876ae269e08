#include "server/encode/FrameEncoder.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <turbojpeg.h>

#include <algorithm>

namespace glyphcast::encode {

FrameEncoder::FrameEncoder() : tj_(tjInitCompress()) {
    if (!tj_) throw ImageWriteError(std::string("TurboJPEG: ") + tjGetErrorStr2(nullptr));
}

FrameEncoder::~FrameEncoder() {
    if (tj_) tjDestroy(static_cast<tjhandle>(tj_));
}

std::vector<std::uint8_t> FrameEncoder::jpeg(const view::Image& image, int quality, bool fullChroma) {
    const int subsampling = fullChroma ? TJSAMP_444 : TJSAMP_420;
    // Compress into a buffer of the worst-case size we own (letting TurboJPEG
    // reuse a buffer with a zero size corrupts the heap).
    std::vector<std::uint8_t> out(tjBufSize(image.width, image.height, subsampling));
    unsigned char* buffer = out.data();
    unsigned long size = static_cast<unsigned long>(out.size());
    if (tjCompress2(static_cast<tjhandle>(tj_), image.rgba.data(), image.width, 0, image.height, TJPF_RGBA, &buffer, &size, subsampling,
                    std::clamp(quality, 1, 100), TJFLAG_NOREALLOC | TJFLAG_FASTDCT) != 0)
        throw ImageWriteError(std::string("JPEG encoding failed: ") + tjGetErrorStr2(static_cast<tjhandle>(tj_)));
    out.resize(size);
    return out;
}

std::vector<std::uint8_t> FrameEncoder::png(const view::Image& image, int level) {
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    auto out = OIIO::ImageOutput::create("frame.png");
    if (!out) throw ImageWriteError("PNG encoding: " + OIIO::geterror());
    OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("png:compressionLevel", std::clamp(level, 0, 9));
    void* proxyPointer = &proxy;
    spec.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxyPointer);
    bool ok = out->open("frame.png", spec) && out->write_image(OIIO::TypeDesc::UINT8, image.rgba.data(), 4);
    ok = out->close() && ok;
    if (!ok) throw ImageWriteError("PNG encoding failed: " + out->geterror());
    return std::vector<std::uint8_t>(bytes.begin(), bytes.end());
}

} // namespace glyphcast::encode