#pragma once

#include "protocol/RenderOptions.h"
#include "renderer/view/Image.h"

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace glyphcast::encode {

// By extension: .png, .jpg/.jpeg, .exr (case-insensitive); nullopt for anything else.
std::optional<protocol::ImageFormat> imageFormatForPath(std::string_view path);

class ImageWriteError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct ImageWriteOptions {
    int jpegQuality = 92;
    int pngCompression = 6;  // zlib level; OIIO 2.4 ignores "Compression" for PNG
};

// Writes `image` through OpenImageIO: PNG and JPEG as 8-bit RGB; EXR as float RGBA plus a Z
// channel holding the view distance when the image has depth. Throws ImageWriteError.
void writeImageFile(const std::string& path, const view::Image& image, const ImageWriteOptions& options = {});

// The same into memory: the bytes of the file writeImageFile would write. Throws ImageWriteError.
std::vector<std::uint8_t> encodeImage(const view::Image& image, protocol::ImageFormat format, const ImageWriteOptions& options = {});

// Reads an image file back as RGBA8 (tests and tools). Throws ImageWriteError.
view::Image readImageFile(const std::string& path);

// Decodes a PNG or JPEG held in memory to RGBA8 (tests and tools). Throws ImageWriteError.
view::Image decodeImage(std::span<const std::uint8_t> bytes);

} // namespace glyphcast::encode