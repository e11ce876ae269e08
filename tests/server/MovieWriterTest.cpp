// MP4 movies through libavformat/libavcodec: the frames written decode back to as many frames,
// of the size asked for (odd sizes evened), looking like what went in; bad input is refused.

#include "server/encode/MovieWriter.h"

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cmath>

namespace glyphcast {
namespace {

view::Image gradient(int w, int h, int shift) {
    view::Image img;
    img.width = w;
    img.height = h;
    img.rgba.resize(static_cast<std::size_t>(w) * h * 4);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            std::uint8_t* p = &img.rgba[(static_cast<std::size_t>(y) * w + x) * 4];
            p[0] = static_cast<std::uint8_t>((x * 255) / (w - 1));
            p[1] = static_cast<std::uint8_t>((y * 255) / (h - 1));
            p[2] = static_cast<std::uint8_t>((shift * 20) & 255);
            p[3] = 255;
        }
    return img;
}

TEST(MovieWriter, FramesDecodeBackToTheirCountSizeAndLook) {
    if (!encode::movieWriterAvailable()) GTEST_SKIP() << "built without MP4";
    EXPECT_EQ(encode::movieEncoderName(), "libx264");
    test::TempDir dir;
    const auto path = dir.path() / "m.mp4";
    {
        encode::MovieWriter movie(path, 97, 65, 12.0);
        for (int k = 0; k < 14; ++k) movie.add(gradient(97, 65, k));
        EXPECT_THROW(movie.add(gradient(96, 64, 0)), encode::MovieError) << "a frame of another size";
        movie.finish();
        EXPECT_EQ(movie.frames(), 14u);
    }
    const encode::DecodedMovie back = encode::decodeMovie(path);
    EXPECT_EQ(back.frames, 14u);
    EXPECT_EQ(back.width, 96) << "4:2:0 needs even sizes";
    EXPECT_EQ(back.height, 64);
    // The first frame's colours come back within H.264's loss at crf 18 (away from the edges).
    const view::Image want = gradient(97, 65, 0);
    double worst = 0;
    for (int y = 8; y < 56; ++y)
        for (int x = 8; x < 88; ++x)
            for (int c = 0; c < 3; ++c)
                worst = std::max(worst, std::abs(double(back.first.rgba[(static_cast<std::size_t>(y) * 96 + x) * 4 + c]) - want.rgba[(static_cast<std::size_t>(y) * 97 + x) * 4 + c]));
    EXPECT_LT(worst, 12.0);
}

TEST(MovieWriter, AnUnfinishedMovieLeavesNoFileAndBadSizesAreRefused) {
    if (!encode::movieWriterAvailable()) GTEST_SKIP() << "built without MP4";
    test::TempDir dir;
    const auto path = dir.path() / "gone.mp4";
    {
        encode::MovieWriter movie(path, 32, 32, 24.0);
        movie.add(gradient(32, 32, 1));
    }
    EXPECT_FALSE(std::filesystem::exists(path));
    EXPECT_THROW(encode::MovieWriter(dir.path() / "x.mp4", 1, 1, 24.0), encode::MovieError);
    EXPECT_THROW(encode::MovieWriter(dir.path() / "y.mp4", 32, 32, 0.0), encode::MovieError);
    EXPECT_THROW(encode::decodeMovie(dir.path() / "none.mp4"), encode::MovieError);
}

} // namespace
} // namespace glyphcast
