// The render service's GL-free parts on their own: settings messages, scheduling, statistics,
// and frame messages on the wire.

#include "protocol/FrameHeader.h"
#include "server/encode/FrameEncoder.h"
#include "server/service/FrameMessage.h"
#include "server/service/Scheduler.h"
#include "server/service/ServiceStats.h"
#include "server/service/SessionSettings.h"

#include <gtest/gtest.h>

#include <span>

namespace {

using namespace glyphcast;
using namespace glyphcast::service;

std::vector<protocol::DatasetInfo> twoDatasets() {
    protocol::DatasetInfo a, b;
    a.name = "crack";
    a.timesteps = 1;
    b.name = "run";
    b.timesteps = 10;
    b.colourBy = {"c_pe", "vx"};
    return {a, b};
}

TEST(SessionSettings, ADataSetChangeStartsAtItsFirstTimestepWithTypeColours) {
    service::SessionSettings current;
    protocol::Settings m;
    m.dataset = "run";
    m.timestep = 7;
    m.colourBy = "vx";
    auto next = service::applySettings(current, m, twoDatasets());
    ASSERT_TRUE(std::holds_alternative<service::SessionSettings>(next));
    service::SessionSettings s = std::get<service::SessionSettings>(next);
    EXPECT_EQ(s.dataset, 1u);
    EXPECT_EQ(s.timestep, 7u);
    EXPECT_EQ(s.colourBy, "vx");
    protocol::Settings back;
    back.dataset = "crack";
    s = std::get<service::SessionSettings>(service::applySettings(s, back, twoDatasets()));
    EXPECT_EQ(s.dataset, 0u);
    EXPECT_EQ(s.timestep, 0u) << "timesteps belong to a data set";
    EXPECT_EQ(s.colourBy, "") << "columns belong to a data set";
    protocol::Settings quality;
    quality.interactiveQuality = 40;
    quality.culling = protocol::CullingMode::None;
    s = std::get<service::SessionSettings>(service::applySettings(s, quality, twoDatasets()));
    EXPECT_EQ(s.interactiveQuality, 40);
    EXPECT_EQ(s.culling, protocol::CullingMode::None);
    EXPECT_EQ(s.dataset, 0u) << "fields not in the message stay";
}

TEST(SessionSettings, WhatTheDataDoesNotHoldIsRefusedWithItsReason) {
    struct Case {
        protocol::Settings m;
        protocol::ErrorCode code;
        const char* message;
    };
    protocol::Settings unknown, late, column;
    unknown.dataset = "nowhere";
    late.dataset = "run";
    late.timestep = 10;
    column.colourBy = "c_pe";  // the first data set has no columns
    for (const Case& c : {Case{unknown, protocol::ErrorCode::UnknownDataset, "no data set named \"nowhere\""},
                          Case{late, protocol::ErrorCode::BadMessage, "timestep 10 of \"run\", which has 10"},
                          Case{column, protocol::ErrorCode::BadMessage, "\"crack\" has no column \"c_pe\" to colour by"}}) {
        auto next = service::applySettings(service::SessionSettings{}, c.m, twoDatasets());
        ASSERT_TRUE(std::holds_alternative<protocol::Error>(next)) << c.message;
        EXPECT_EQ(std::get<protocol::Error>(next).code, c.code) << c.message;
        EXPECT_EQ(std::get<protocol::Error>(next).message, c.message);
    }
}

struct TestSession : service::FramePacing {};

TEST(Scheduler, ASessionIsDueForAChangeOrAStillOnceItsCameraRests) {
    using namespace std::chrono_literals;
    const auto t0 = service::SchedulerClock::now();
    auto never = service::SchedulerClock::time_point::max();
    TestSession s;
    s.haveCamera = s.haveViewport = true;
    s.version = 1;
    s.changedAt = t0;
    EXPECT_TRUE(service::frameDue(s, t0, 300ms, &never)) << "a changed camera";
    s.rendering = true;
    EXPECT_FALSE(service::frameDue(s, t0, 300ms, &never)) << "one frame at a time";
    s.rendering = false;
    s.shownVersion = 1;
    auto wake = service::SchedulerClock::time_point::max();
    EXPECT_FALSE(service::frameDue(s, t0 + 100ms, 300ms, &wake));
    EXPECT_EQ(wake, t0 + 300ms) << "the still is due when the camera has rested 300 ms";
    EXPECT_TRUE(service::frameDue(s, t0 + 300ms, 300ms, &never));
    // A frame that reached the viewer 350 ms after the change (a slow render or link): the
    // camera has rested only from then.
    s.shownAt = t0 + 350ms;
    wake = service::SchedulerClock::time_point::max();
    EXPECT_FALSE(service::frameDue(s, t0 + 400ms, 300ms, &wake)) << "no pause yet: the viewer saw the frame 50 ms ago";
    EXPECT_EQ(wake, t0 + 650ms);
    EXPECT_TRUE(service::frameDue(s, t0 + 650ms, 300ms, &never));
    s.shownAt = {};
    s.inFlight = true;
    EXPECT_FALSE(service::frameDue(s, t0 + 400ms, 300ms, &never)) << "not before the last frame is acknowledged";
    s.inFlight = false;
    s.stillVersion = 1;
    wake = service::SchedulerClock::time_point::max();
    EXPECT_FALSE(service::frameDue(s, t0 + 400ms, 300ms, &wake)) << "nothing changed: nothing to render";
    EXPECT_EQ(wake, service::SchedulerClock::time_point::max());
    TestSession blind;
    blind.version = 1;
    EXPECT_FALSE(service::frameDue(blind, t0, 300ms, &never)) << "no camera or viewport yet";
}

TEST(Scheduler, SessionsAreServedRoundRobinAndStillsWaitForAMovingViewer) {
    using namespace std::chrono_literals;
    const auto t0 = service::SchedulerClock::now();
    std::map<std::uint64_t, std::shared_ptr<TestSession>> sessions;
    for (std::uint64_t id : {1, 2, 3}) {
        auto s = std::make_shared<TestSession>();
        s->haveCamera = s->haveViewport = true;
        s->version = 1;
        sessions[id] = s;
    }
    auto wake = service::SchedulerClock::time_point::max();
    EXPECT_EQ(service::nextDue(sessions, 0, t0, 300ms, &wake), 1u);
    EXPECT_EQ(service::nextDue(sessions, 1, t0, 300ms, &wake), 2u);
    EXPECT_EQ(service::nextDue(sessions, 3, t0, 300ms, &wake), 1u) << "wraps around";
    sessions[1]->inFlight = true;
    EXPECT_EQ(service::nextDue(sessions, 3, t0, 300ms, &wake), 2u) << "skips a session waiting for its ack";
    for (auto& [id, s] : sessions) s->shownVersion = s->stillVersion = 1;
    EXPECT_FALSE(service::nextDue(sessions, 0, t0, 300ms, &wake));
    // A viewer moved 100 ms ago: stills wait until it has rested, or a second since the last.
    EXPECT_EQ(service::stillsHeldUntil(t0 - 100ms, t0 - 200ms, 300ms, 1000ms), t0 + 200ms);
    EXPECT_EQ(service::stillsHeldUntil(t0, t0 - 900ms, 300ms, 1000ms), t0 + 100ms) << "never starved more than a second";
}

TEST(ServiceStats, CountsFramesAndTakesPercentilesOfTheRecentOnes) {
    service::ServiceStats stats;
    const auto t0 = service::ServiceStats::Clock::now();
    for (int i = 1; i <= 100; ++i) stats.frameSent(t0 + std::chrono::milliseconds(10 * i), i, i / 10.0, i % 10 == 0, 1000, 5);
    stats.superseded();
    const service::StatsSnapshot s = stats.snapshot(t0 + std::chrono::seconds(6), 3);
    EXPECT_EQ(s.sessions, 3u);
    EXPECT_EQ(s.frames, 100u);
    EXPECT_EQ(s.stills, 10u);
    EXPECT_EQ(s.dropped, 1u);
    EXPECT_EQ(s.bytesSent, 100000u);
    EXPECT_EQ(s.gpuBytes, 5u);
    EXPECT_DOUBLE_EQ(s.renderP50, 51.0);
    EXPECT_DOUBLE_EQ(s.renderP99, 99.0);
    EXPECT_NEAR(s.encodeP95, 9.5, 1e-9);
    // Frames at 0.01..1.0 s, seen at 6 s: those of the last 5 s are the ones after 1 s.
    EXPECT_DOUBLE_EQ(s.fps, 0.0);
    EXPECT_DOUBLE_EQ(stats.snapshot(t0 + std::chrono::milliseconds(5500), 0).fps, 50.0 / 5.0);
    EXPECT_EQ(service::percentile({}, 0.5), 0.0);
}

TEST(FrameMessage, IsTheHeaderThenTheEncodedImageForItsKind) {
    view::Image image;
    image.width = 32;
    image.height = 16;
    image.rgba.assign(32 * 16 * 4, 200);
    for (std::size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = 255;  // frames are opaque
    encode::FrameEncoder encoder;
    service::FrameEncoding encoding;
    encoding.stillFormat = protocol::ImageFormat::Png;
    const service::EncodedImage moving = service::encodeFrame(encoder, image, protocol::FrameKind::Interactive, encoding);
    const service::EncodedImage still = service::encodeFrame(encoder, image, protocol::FrameKind::Still, encoding);
    EXPECT_EQ(moving.codec, protocol::Codec::Jpeg);
    EXPECT_EQ(still.codec, protocol::Codec::Png);
    EXPECT_EQ(encode::decodeImage(still.bytes).rgba, image.rgba) << "stills are lossless";
    protocol::FrameHeader header;
    header.frameId = 42;
    header.cameraSeq = 7;
    header.width = 32;
    header.height = 16;
    header.kind = protocol::FrameKind::Still;
    const auto message = service::frameMessage(header, still);
    ASSERT_EQ(message->size(), protocol::FrameHeader::kBytes + still.bytes.size());
    std::string error;
    const auto decoded = protocol::decodeFrameHeader(std::span(reinterpret_cast<const std::uint8_t*>(message->data()), message->size()), &error);
    ASSERT_TRUE(decoded) << error;
    EXPECT_EQ(decoded->frameId, 42u);
    EXPECT_EQ(decoded->codec, protocol::Codec::Png);
    EXPECT_EQ(decoded->payloadBytes, still.bytes.size());
}

} // namespace
