#include "tests/support/TestSupport.h"

#include "server/encode/ImageFile.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <random>

namespace glyphcast::test {

TempDir::TempDir() {
    std::random_device rd;
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "glyphcast";
    std::replace(name.begin(), name.end(), '/', '_');
    path_ = std::filesystem::temp_directory_path() / ("glyphcast-" + name + "-" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
}

std::string TempDir::write(const std::string& name, const std::string& contents) const {
    const std::string p = file(name);
    std::ofstream out(p, std::ios::binary);
    out << contents;
    return p;
}

std::filesystem::path outputDir() {
    const char* env = std::getenv("GLYPHCAST_TEST_OUTPUT");
    std::filesystem::path dir = env && *env ? env : "test-output";
    std::filesystem::create_directories(dir);
    return dir;
}

ImageDiff compareImages(const view::Image& actual, const view::Image& expected, int tolerance, std::uint64_t budget, const std::string& name) {
    ImageDiff d;
    d.width = actual.width;
    d.height = actual.height;
    if (actual.width != expected.width || actual.height != expected.height) {
        d.differing = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(actual.width) * static_cast<std::uint64_t>(actual.height));
        return d;
    }
    view::Image diff = actual;
    for (std::size_t i = 0; i < actual.rgba.size() / 4; ++i) {
        int worst = 0;
        for (int c = 0; c < 3; ++c)
            worst = std::max(worst, std::abs(int(actual.rgba[4 * i + static_cast<std::size_t>(c)]) - int(expected.rgba[4 * i + static_cast<std::size_t>(c)])));
        d.largest = std::max(d.largest, worst);
        const bool bad = worst > tolerance;
        d.differing += bad ? 1 : 0;
        diff.rgba[4 * i + 0] = bad ? 255 : static_cast<std::uint8_t>(std::min(255, worst * 16));
        diff.rgba[4 * i + 1] = bad ? 0 : static_cast<std::uint8_t>(std::min(255, worst * 16));
        diff.rgba[4 * i + 2] = bad ? 0 : static_cast<std::uint8_t>(std::min(255, worst * 16));
        diff.rgba[4 * i + 3] = 255;
    }
    if (!name.empty() && d.differing > budget) {
        const std::filesystem::path dir = outputDir();
        encode::writeImageFile((dir / (name + "-actual.png")).string(), actual);
        encode::writeImageFile((dir / (name + "-expected.png")).string(), expected);
        encode::writeImageFile((dir / (name + "-diff.png")).string(), diff);
        std::fprintf(stderr, "wrote %s-{actual,expected,diff}.png to %s\n", name.c_str(), dir.string().c_str());
    }
    return d;
}

std::uint64_t coveredPixels(const view::Image& image, const view::Image& background, int tolerance) {
    std::uint64_t n = 0;
    for (std::size_t i = 0; i < image.rgba.size() / 4; ++i) {
        int worst = 0;
        for (int c = 0; c < 3; ++c)
            worst = std::max(worst, std::abs(int(image.rgba[4 * i + static_cast<std::size_t>(c)]) - int(background.rgba[4 * i + static_cast<std::size_t>(c)])));
        n += worst > tolerance ? 1 : 0;
    }
    return n;
}

} // namespace glyphcast::test
