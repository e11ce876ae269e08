// The link estimate the stream's budget follows: a slow link's rate and round trip are found
// from frames of different sizes, frames too alike in size are read with the round trip found
// before, a fast link is no limit, and the budget is half the rate within the viewer's cap.
// JPEG keeps to a budget through its quality, then its resolution.

#include "server/service/StreamBudget.h"

#include <gtest/gtest.h>

namespace glyphcast::service {
namespace {

using Clock = LinkEstimator::Clock;
using std::chrono::microseconds;

// Frames of `bytes(k)` through a link of `kbps` with `roundTripMs`, each acknowledged before
// the next, which takes 30 ms to render.
template <class Bytes>
void carry(LinkEstimator& link, int frames, double kbps, double roundTripMs, Bytes bytes, std::uint64_t first = 1) {
    static Clock::time_point t = Clock::now();
    for (int k = 0; k < frames; ++k) {
        const std::size_t b = bytes(k);
        link.sent(first + k, b, t);
        t += microseconds(static_cast<long>((roundTripMs + b * 8.0 / kbps) * 1000.0));
        link.acked(first + k, t);
        t += microseconds(30000);  // the next frame's render
    }
}

TEST(LinkEstimator, ASlowLinksRateAndRoundTripComeFromFramesOfDifferentSizes) {
    LinkEstimator link;
    EXPECT_FALSE(link.kbps()) << "nothing measured yet";
    EXPECT_EQ(link.budgetKbps(0), 0);
    EXPECT_EQ(link.budgetKbps(5000), 5000) << "the viewer's cap alone";
    carry(link, 30, 2000, 40, [](int k) { return 20000 + 15000 * (k % 3); });  // 2 Mbit/s, 40 ms
    ASSERT_TRUE(link.kbps());
    EXPECT_NEAR(*link.kbps(), 2000, 20);
    EXPECT_NEAR(link.roundTripMs(), 40, 1);
    // The rest of each round is the 30 ms render: the budget is that share of the rate.
    EXPECT_NEAR(link.restMs(), 30, 0.5);
    const double share = link.restMs() / (link.restMs() + link.delayMs());  // ~0.13 here
    EXPECT_NEAR(link.budgetKbps(0), 2000 * share, 2);
    EXPECT_LT(link.budgetKbps(0), 1000);
    EXPECT_EQ(link.budgetKbps(100), 100) << "within the viewer's cap";
    EXPECT_EQ(link.budgetKbps(0, 500), 500) << "never under the floor";
    EXPECT_EQ(link.budgetKbps(0, 1500), 1000) << "nor more than half the link for it";

    // Now every frame alike (a budget holds them): the round trip found before still applies,
    // so the rate stays the link's and does not spiral down with the frames.
    carry(link, 30, 2000, 40, [](int) { return 12000; }, 100);
    ASSERT_TRUE(link.kbps());
    EXPECT_NEAR(*link.kbps(), 2000, 40);
}

TEST(LinkEstimator, AFastLinkIsNoLimitAndStrayAcksAreIgnored) {
    LinkEstimator link;
    carry(link, 30, 1e6, 3, [](int k) { return 60000 + 30000 * (k % 2); });  // 1 Gbit/s: transfers of < 1 ms
    EXPECT_FALSE(link.kbps());
    EXPECT_EQ(link.budgetKbps(0), 0);
    const std::size_t n = link.samples();
    link.acked(12345, Clock::now());  // never sent
    link.acked(30, Clock::now());     // acknowledged already
    EXPECT_EQ(link.samples(), n);
}

// A fast link behind a busy server (the sanitizer build's, a loaded machine's): acknowledgements
// come 5 to 40 ms late whatever the frame's size, so a line through them can find a slope by
// chance. Sizes that hardly explain the delays are no link rate, and set no budget.
TEST(LinkEstimator, DelaysTheSizesDoNotExplainAreNoLinkRate) {
    LinkEstimator link;
    Clock::time_point t = Clock::now();
    const double noise[] = {31, 7, 22, 38, 5, 19, 27, 12, 40, 9, 25, 16};
    for (int k = 0; k < 24; ++k) {
        const std::size_t bytes = 1000 + 800 * static_cast<std::size_t>(k % 3);  // 8 to 21 kbit
        link.sent(static_cast<std::uint64_t>(k + 1), bytes, t);
        // A 1 Gbit/s link (microseconds a frame) and a delay of the server's.
        t += microseconds(static_cast<long>(noise[k % 12] * 1000.0 + bytes * 8.0 / 1e6 * 1000.0) + 3000 * (k % 3));
        link.acked(static_cast<std::uint64_t>(k + 1), t);
        t += microseconds(30000);
    }
    EXPECT_FALSE(link.kbps()) << *link.kbps() << " kbit/s from noise";
    EXPECT_EQ(link.budgetKbps(0), 0);
}

TEST(JpegBudget, QualityStepsDownThenResolutionAndBackUpResolutionFirst) {
    JpegBudget b;
    EXPECT_EQ(b.qualityFor(80), 80) << "no budget: the session's own";
    // 1000 kbit/s at 100 ms a frame: 12.5 kB a frame; frames of 40 kB are over.
    for (int k = 0; k < 5; ++k) b.update(40000, 100, 1000, 80);
    EXPECT_EQ(b.qualityFor(80), JpegBudget::kLowestQuality);
    EXPECT_DOUBLE_EQ(b.scale, 1.0) << "quality goes first";
    for (int k = 0; k < 20; ++k) b.update(40000, 100, 1000, 80);
    EXPECT_DOUBLE_EQ(b.scale, JpegBudget::kLowestScale) << "then resolution, down to a quarter";
    b.update(12000, 100, 1000, 80);  // within the share: held
    EXPECT_DOUBLE_EQ(b.scale, JpegBudget::kLowestScale);
    for (int k = 0; k < 7; ++k) b.update(3000, 100, 1000, 80);
    EXPECT_DOUBLE_EQ(b.scale, 1.0) << "small frames: resolution back first";
    EXPECT_EQ(b.qualityFor(80), JpegBudget::kLowestQuality);
    for (int k = 0; k < 20; ++k) b.update(3000, 100, 1000, 80);
    EXPECT_EQ(b.qualityFor(80), 80) << "then quality, to the session's own at most";
    EXPECT_EQ(b.qualityFor(60), 60);
    b.update(40000, 100, 0, 80);
    EXPECT_EQ(b.quality, 0) << "the budget lifted: as the session asked";
    EXPECT_DOUBLE_EQ(b.scale, 1.0);
}

} // namespace
} // namespace glyphcast::service
