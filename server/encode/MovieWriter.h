#pragma once

// MP4 movies (H.264, yuv420p) through Debian's libavformat and libavcodec (libx264), frame by
// frame, so a movie job's frames become a movie as they are rendered and nobody needs ffmpeg by
// hand. Built only where CMake finds those libraries (GLYPHCAST_HAVE_MP4); elsewhere
// movieWriterAvailable() is false and open() throws.

#include "renderer/view/Image.h"

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

namespace glyphcast::encode {

class MovieError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Whether this build writes MP4 (and which encoder: "libx264", or "" without one).
bool movieWriterAvailable();
std::string movieEncoderName();

class MovieWriter {
public:
    // A movie of width x height (odd sizes lose their last column or row: 4:2:0 needs even
    // ones) at `fps` frames a second, written to `path` (moov first: it plays while it downloads).
    // crf: x264's constant rate factor (18: visually lossless). Throws MovieError.
    MovieWriter(const std::filesystem::path& path, int width, int height, double fps, int crf = 18);
    ~MovieWriter();  // an unfinished movie is abandoned (its file removed)
    MovieWriter(const MovieWriter&) = delete;
    MovieWriter& operator=(const MovieWriter&) = delete;

    // The next frame, RGBA8 rows top-down, of the movie's size (before evening). Throws MovieError.
    void add(const view::Image& frame);
    // Flushes the encoder and writes the index; the file is complete after this. Throws MovieError.
    void finish();
    std::size_t frames() const { return frames_; }

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    std::size_t frames_ = 0;
};

// A movie decoded whole (tests and tools): how many frames its video decodes to, their size,
// and the first one (RGBA8, rows top-down). Throws MovieError.
struct DecodedMovie {
    std::size_t frames = 0;
    int width = 0, height = 0;
    view::Image first;
};
DecodedMovie decodeMovie(const std::filesystem::path& path);

} // namespace glyphcast::encode
