#pragma once

#include "renderer/view/Image.h"

#include <cstdint>
#include <filesystem>
#include <string>

namespace glyphcast::test {

// A fresh directory for one test's files, removed when the object dies.
class TempDir {
public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::filesystem::path& path() const { return path_; }
    std::string file(const std::string& name) const { return (path_ / name).string(); }
    // Writes `contents` to a file in the directory and returns its path.
    std::string write(const std::string& name, const std::string& contents) const;

private:
    std::filesystem::path path_;
};

// Where tests write images on failure: $GLYPHCAST_TEST_OUTPUT, else ./test-output.
std::filesystem::path outputDir();

struct ImageDiff {
    int width = 0, height = 0;
    std::uint64_t differing = 0;  // pixels with any channel off by more than the tolerance
    int largest = 0;              // largest channel difference seen
};

// Compares RGB per pixel. With a non-empty `name`, and when more than `budget` pixels
// differ, writes NAME-actual.png, NAME-expected.png and NAME-diff.png to outputDir().
ImageDiff compareImages(const view::Image& actual, const view::Image& expected, int tolerance, std::uint64_t budget, const std::string& name);

// Number of pixels that differ from the background colour by more than `tolerance`.
std::uint64_t coveredPixels(const view::Image& image, const view::Image& background, int tolerance = 2);

} // namespace glyphcast::test
