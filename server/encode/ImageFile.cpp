#include "server/encode/ImageFile.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <limits>

namespace glyphcast::encode {

std::optional<protocol::ImageFormat> imageFormatForPath(std::string_view path) {
    const std::size_t dot = path.find_last_of('.');
    if (dot == std::string_view::npos) return std::nullopt;
    std::string ext(path.substr(dot + 1));
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return protocol::parseImageFormat(ext);
}

namespace {

// Writes through OIIO to `name` (its extension picks the format), or into `proxy` when given.
void writeImage(const std::string& name, protocol::ImageFormat format, const view::Image& image, const ImageWriteOptions& options, OIIO::Filesystem::IOProxy* proxy) {
    auto out = OIIO::ImageOutput::create(name);
    if (!out) throw ImageWriteError(name + ": " + OIIO::geterror());
    if (proxy && !out->supports("ioproxy")) throw ImageWriteError(name + ": this OpenImageIO cannot write the format to memory");
    auto attachProxy = [&](OIIO::ImageSpec& spec) {
        if (!proxy) return;
        void* pointer = proxy;
        spec.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &pointer);
    };
    bool ok = false;
    if (format == protocol::ImageFormat::Exr) {
        const bool withDepth = !image.viewDepth.empty();
        const int channels = withDepth ? 5 : 4;
        OIIO::ImageSpec spec(image.width, image.height, channels, OIIO::TypeDesc::FLOAT);
        spec.channelnames = {"R", "G", "B", "A"};
        if (withDepth) {
            spec.channelnames.push_back("Z");
            spec.z_channel = 4;
        }
        attachProxy(spec);
        std::vector<float> pixels(static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * static_cast<std::size_t>(channels));
        for (std::size_t i = 0, n = pixels.size() / static_cast<std::size_t>(channels); i < n; ++i) {
            for (std::size_t c = 0; c < 4; ++c) pixels[i * static_cast<std::size_t>(channels) + c] = image.rgba[4 * i + c] / 255.0f;
            if (withDepth) pixels[i * 5 + 4] = image.viewDepth[i];
        }
        ok = out->open(name, spec) && out->write_image(OIIO::TypeDesc::FLOAT, pixels.data());
    } else {
        OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::UINT8);
        if (format == protocol::ImageFormat::Jpeg) spec.attribute("Compression", "jpeg:" + std::to_string(std::clamp(options.jpegQuality, 1, 100)));
        else spec.attribute("png:compressionLevel", std::clamp(options.pngCompression, 0, 9));
        attachProxy(spec);
        // Three channels read out of RGBA pixels: a 4-byte x stride skips alpha.
        ok = out->open(name, spec) && out->write_image(OIIO::TypeDesc::UINT8, image.rgba.data(), 4);
    }
    ok = out->close() && ok;
    if (!ok) throw ImageWriteError(name + ": " + out->geterror());
}

} // namespace

void writeImageFile(const std::string& path, const view::Image& image, const ImageWriteOptions& options) {
    const auto format = imageFormatForPath(path);
    if (!format) throw ImageWriteError(path + ": unknown image format (use .png, .jpg or .exr)");
    writeImage(path, *format, image, options, nullptr);
}

std::vector<std::uint8_t> encodeImage(const view::Image& image, protocol::ImageFormat format, const ImageWriteOptions& options) {
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    const char* name = format == protocol::ImageFormat::Png ? "image.png" : format == protocol::ImageFormat::Jpeg ? "image.jpg" : "image.exr";
    writeImage(name, format, image, options, &proxy);
    return std::vector<std::uint8_t>(bytes.begin(), bytes.end());
}

namespace {

// The first subimage as RGBA8 (alpha 255 where the file has none); `what` names it in errors.
view::Image readRgba(std::unique_ptr<OIIO::ImageInput> in, const std::string& what) {
    if (!in) throw ImageWriteError(what + ": " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    view::Image image;
    image.width = spec.width;
    image.height = spec.height;
    image.rgba.assign(static_cast<std::size_t>(spec.width) * static_cast<std::size_t>(spec.height) * 4, 255);
    const int channels = std::min(spec.nchannels, 4);
    const bool ok = in->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, image.rgba.data(), 4);
    in->close();
    if (!ok) throw ImageWriteError(what + ": " + in->geterror());
    return image;
}

} // namespace

view::Image readImageFile(const std::string& path) { return readRgba(OIIO::ImageInput::open(path), path); }

view::Image decodeImage(std::span<const std::uint8_t> bytes) {
    const bool png = bytes.size() >= 4 && bytes[0] == 0x89 && bytes[1] == 'P';
    const bool jpeg = bytes.size() >= 3 && bytes[0] == 0xff && bytes[1] == 0xd8;
    if (!png && !jpeg) throw ImageWriteError("not a PNG or JPEG image");
    OIIO::Filesystem::IOMemReader proxy(const_cast<std::uint8_t*>(bytes.data()), bytes.size());
    OIIO::ImageSpec config;
    void* proxyPointer = &proxy;
    config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxyPointer);
    return readRgba(OIIO::ImageInput::open(png ? "frame.png" : "frame.jpg", &config), "decoding an in-memory image");
}

} // namespace glyphcast::encode