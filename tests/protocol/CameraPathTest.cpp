#include "protocol/CameraPath.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include <cmath>

namespace glyphcast {
namespace {

protocol::CameraPath parse(const std::string& text) {
    auto parsed = protocol::parseCameraPath(text);
    if (auto* e = std::get_if<std::string>(&parsed)) ADD_FAILURE() << *e << " for " << text;
    return std::get<protocol::CameraPath>(parsed);
}

std::vector<protocol::CameraSample> sample(const protocol::CameraPath& path, std::size_t frames, const protocol::Box3& bounds = {glm::dvec3(-1.0), glm::dvec3(1.0)}) {
    auto s = protocol::samplePath(path, frames, bounds, 1.0);
    if (auto* e = std::get_if<std::string>(&s)) {
        ADD_FAILURE() << *e;
        return {};
    }
    return std::get<std::vector<protocol::CameraSample>>(s);
}

std::string parseError(const std::string& text) {
    auto parsed = protocol::parseCameraPath(text);
    const auto* e = std::get_if<std::string>(&parsed);
    return e ? *e : std::string("(accepted)");
}

double angleDegrees(const glm::dvec3& a, const glm::dvec3& b) {
    return glm::degrees(std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0)));
}

const char* kFourKeys = R"({"keyframes":[
  {"time":0,"eye":[0,0,10],"target":[0,0,0]},
  {"time":1,"eye":[10,0,0],"target":[0,0,0],"fov":40},
  {"time":3,"eye":[0,5,-10],"target":[1,0,0]},
  {"time":4,"eye":[-10,0,0],"target":[0,0,0],"up":[0,1,0.2]}]})";

TEST(CameraPath, KeyframesAreHitExactly) {
    const protocol::CameraPath path = parse(kFourKeys);
    EXPECT_DOUBLE_EQ(path.duration(), 4.0);
    // 41 frames over 4 s: every 0.1 s, so frames 0, 10, 30, 40 fall on the keys.
    const auto frames = sample(path, 41);
    ASSERT_EQ(frames.size(), 41u);
    const auto& keys = std::get<std::vector<protocol::PathKeyframe>>(path.shape);
    const std::size_t at[] = {0, 10, 30, 40};
    for (std::size_t k = 0; k < 4; ++k) {
        const protocol::Camera& c = frames[at[k]].camera;
        EXPECT_NEAR(glm::length(c.eye - keys[k].camera.eye), 0.0, 1e-9) << "key " << k;
        EXPECT_NEAR(glm::length(c.target - keys[k].camera.target), 0.0, 1e-9) << "key " << k;
        EXPECT_NEAR(c.fovYDegrees, keys[k].camera.fovYDegrees, 1e-9);
    }
    EXPECT_DOUBLE_EQ(frames.front().time, 0.0);
    EXPECT_DOUBLE_EQ(frames.back().time, 4.0);
}

TEST(CameraPath, CatmullRomIsContinuousInPositionAndVelocity) {
    const protocol::CameraPath path = parse(kFourKeys);
    const std::size_t n = 4001;  // 1 ms apart
    const auto frames = sample(path, n);
    ASSERT_EQ(frames.size(), n);
    const double dt = 4.0 / static_cast<double>(n - 1);
    double maxStep = 0.0, maxAccelJump = 0.0;
    for (std::size_t k = 1; k + 1 < n; ++k) {
        const glm::dvec3 v0 = (frames[k].camera.eye - frames[k - 1].camera.eye) / dt;
        const glm::dvec3 v1 = (frames[k + 1].camera.eye - frames[k].camera.eye) / dt;
        maxStep = std::max(maxStep, glm::length(frames[k].camera.eye - frames[k - 1].camera.eye));
        // C1: the velocity changes by O(dt) from one millisecond to the next, also across keys.
        maxAccelJump = std::max(maxAccelJump, glm::length(v1 - v0));
    }
    EXPECT_LT(maxStep, 0.05);       // no jumps: the fastest segment moves ~20 units/s
    EXPECT_LT(maxAccelJump, 0.5);   // a kink at a key would show as a jump of order 10
}

TEST(CameraPath, LinearInterpolationIsStraight) {
    const protocol::CameraPath path = parse(R"({"interpolation":"linear","keyframes":[
      {"time":0,"eye":[0,0,10],"target":[0,0,0]},{"time":2,"eye":[4,0,10],"target":[0,0,0]},{"time":3,"eye":[4,6,10],"target":[0,0,0]}]})");
    const auto frames = sample(path, 7);  // every 0.5 s
    EXPECT_NEAR(frames[1].camera.eye.x, 1.0, 1e-12);
    EXPECT_NEAR(frames[1].camera.eye.y, 0.0, 1e-12);
    EXPECT_NEAR(frames[5].camera.eye.y, 3.0, 1e-12);
}

TEST(CameraPath, UpVectorDoesNotFlipOverThePole) {
    // The eye goes over the top of the target and down the far side, its up keyed as a camera
    // pitching over would have it: +y, then -z at the top, then -y. World +y, which a naive
    // look-at would use throughout, is parallel to the view at the top and flips the image
    // there; the interpolated up must turn smoothly instead.
    const protocol::CameraPath path = parse(R"({"keyframes":[
      {"time":0,"eye":[0,0,10],"target":[0,0,0],"up":[0,1,0]},
      {"time":1,"eye":[0,10,0.0001],"target":[0,0,0],"up":[0,0,-1]},
      {"time":2,"eye":[0,0,-10],"target":[0,0,0],"up":[0,-1,0]}]})");
    const auto frames = sample(path, 401);
    ASSERT_EQ(frames.size(), 401u);
    double worst = 0.0;
    for (std::size_t k = 1; k < frames.size(); ++k) {
        const protocol::CameraFrame a = protocol::cameraFrame(frames[k - 1].camera), b = protocol::cameraFrame(frames[k].camera);
        worst = std::max(worst, angleDegrees(a.up, b.up));
        EXPECT_LT(std::abs(glm::dot(frames[k].camera.up, b.forward)), 1e-9);  // orthogonal to the view
    }
    EXPECT_LT(worst, 5.0);
}

TEST(CameraPath, OppositeKeyedUpsRollInsteadOfVanishing) {
    // Keyed ups of +y and -y blend through zero half way; the carried-over up bridges the gap.
    const protocol::CameraPath path = parse(R"({"keyframes":[
      {"time":0,"eye":[0,0,10],"target":[0,0,0],"up":[0,1,0]},
      {"time":1,"eye":[0,0,10],"target":[0,0,0.001],"up":[0,-1,0]}]})");
    const auto frames = sample(path, 101);
    ASSERT_EQ(frames.size(), 101u);
    EXPECT_NEAR(angleDegrees(frames.front().camera.up, glm::dvec3(0, 1, 0)), 0.0, 1e-9);
    EXPECT_NEAR(angleDegrees(frames.back().camera.up, glm::dvec3(0, -1, 0)), 0.0, 1e-6);
    // The half turn is spread over frames, not taken in one.
    double worst = 0.0;
    for (std::size_t k = 1; k < frames.size(); ++k) worst = std::max(worst, angleDegrees(frames[k - 1].camera.up, frames[k].camera.up));
    EXPECT_LT(worst, 30.0) << "largest change of up between frames, degrees";
}

TEST(CameraPath, UpIsCarriedWhereTheViewTurnsParallelToIt) {
    // A keyed up of +y throughout, and a fly-through that looks straight down for a moment:
    // the carried-over up bridges it instead of failing or spinning.
    const protocol::CameraPath path = parse(R"({"keyframes":[
      {"time":0,"eye":[-5,10,1],"target":[-5,0,0]},
      {"time":1,"eye":[5,10,1],"target":[5,0,0]}],"interpolation":"linear"})");
    const auto frames = sample(path, 101);
    ASSERT_EQ(frames.size(), 101u);
    for (std::size_t k = 1; k < frames.size(); ++k)
        EXPECT_LT(angleDegrees(protocol::cameraFrame(frames[k - 1].camera).right, protocol::cameraFrame(frames[k].camera).right), 5.0) << k;
}

TEST(CameraPath, OrbitKeepsItsDistanceAndLoops) {
    const protocol::Box3 box{glm::dvec3(0.0), glm::dvec3(10.0, 4.0, 2.0)};
    const protocol::CameraPath path = parse(R"({"orbit":{"duration":1}})");
    EXPECT_TRUE(path.closed());
    EXPECT_EQ(protocol::pathFrameCount(path, 24.0), 24u);  // a loop: frame 24 would repeat frame 0
    const auto frames = sample(path, 24, box);
    ASSERT_EQ(frames.size(), 24u);
    const double d0 = glm::length(frames[0].camera.eye - box.centre());
    for (const protocol::CameraSample& s : frames) {
        EXPECT_NEAR(glm::length(s.camera.eye - box.centre()), d0, 1e-9 * d0);
        EXPECT_NEAR(s.camera.eye.y, box.centre().y, 1e-9);  // about +y through the centre
        EXPECT_EQ(s.camera.target, box.centre());
    }
    // 15 degrees a frame, starting in front (+z).
    EXPECT_NEAR(angleDegrees(frames[0].camera.eye - box.centre(), glm::dvec3(0, 0, 1)), 0.0, 1e-9);
    EXPECT_NEAR(angleDegrees(frames[1].camera.eye - box.centre(), frames[0].camera.eye - box.centre()), 15.0, 1e-9);
    // The default distance frames the whole box: every corner inside the view cone.
    const protocol::Camera& c = frames[0].camera;
    for (int i = 0; i < 8; ++i) EXPECT_LT(angleDegrees(box.corner(i) - c.eye, c.target - c.eye), 15.0);
}

TEST(CameraPath, FlyAndZoomGenerators) {
    const protocol::CameraPath fly = parse(R"({"fly":{"from":[0,0,10],"to":[0,0,-10],"duration":2},"timesteps":[0,10]})");
    EXPECT_FALSE(fly.closed());
    EXPECT_EQ(protocol::pathFrameCount(fly, 5.0), 11u);
    const auto f = sample(fly, 11);
    EXPECT_NEAR(f[5].camera.eye.z, 0.0, 1e-12);
    EXPECT_NEAR(f[5].camera.target.z, -20.0, 1e-12);  // looking ahead along the line
    EXPECT_EQ(f[0].timestep, 0u);
    EXPECT_EQ(f[5].timestep, 5u);
    EXPECT_EQ(f[10].timestep, 10u);

    const protocol::CameraPath zoom = parse(R"({"zoom":{"eye":[0,0,16],"target":[0,0,0],"factor":0.25,"duration":1}})");
    const auto z = sample(zoom, 3);
    EXPECT_NEAR(z[0].camera.eye.z, 16.0, 1e-12);
    EXPECT_NEAR(z[1].camera.eye.z, 8.0, 1e-12);  // geometric: half way in time, half the distance
    EXPECT_NEAR(z[2].camera.eye.z, 4.0, 1e-12);
}

TEST(CameraPath, KeyedTimestepsAreInterpolatedAndHeld) {
    const protocol::CameraPath path = parse(R"({"keyframes":[
      {"time":0,"eye":[0,0,10],"target":[0,0,0]},
      {"time":1,"eye":[0,0,9],"target":[0,0,0],"timestep":2},
      {"time":3,"eye":[0,0,8],"target":[0,0,0],"timestep":6}]})");
    const auto frames = sample(path, 7);  // 0, 0.5, ..., 3
    EXPECT_EQ(frames[0].timestep, 2u);    // held before the first key
    EXPECT_EQ(frames[2].timestep, 2u);
    EXPECT_EQ(frames[4].timestep, 4u);
    EXPECT_EQ(frames[6].timestep, 6u);
}

TEST(CameraPath, BadPathsAreRejectedWithTheirReason) {
    EXPECT_EQ(parseError("[1,2]"), "path must be a JSON object");
    EXPECT_NE(parseError("{").find("not valid JSON"), std::string::npos);
    EXPECT_EQ(parseError("{}"), "a path needs exactly one of \"keyframes\", \"orbit\", \"fly\" or \"zoom\"");
    EXPECT_EQ(parseError(R"({"orbit":{},"zoom":{}})"), "a path needs exactly one of \"keyframes\", \"orbit\", \"fly\" or \"zoom\"");
    EXPECT_EQ(parseError(R"({"keyframes":[]})"), "\"keyframes\" must be a non-empty array");
    EXPECT_EQ(parseError(R"({"keyframes":[{"time":0,"eye":[0,0,1]}]})"), "keyframe 0 needs \"target\"");
    EXPECT_EQ(parseError(R"({"keyframes":[{"time":0,"eye":[0,0,1],"target":[0,0,1]}]})"), "keyframe 0: camera eye and target coincide");
    EXPECT_EQ(parseError(R"({"keyframes":[{"time":1,"eye":[0,0,1],"target":[0,0,0]},{"time":1,"eye":[0,0,2],"target":[0,0,0]}]})"),
              "keyframe 1: \"time\" must be later than the keyframe before");
    EXPECT_EQ(parseError(R"({"keyframes":[{"time":0,"eye":[0,0,1e999],"target":[0,0,0]}]})"), "keyframe 0 \"eye\" must be an array of 3 finite numbers");
    EXPECT_EQ(parseError(R"({"keyframes":[{"time":-1,"eye":[0,0,1],"target":[0,0,0]}]})"), "keyframe 0 \"time\" must be a finite number in [0, 86400]");
    EXPECT_EQ(parseError(R"({"keyframes":[{"time":0,"eye":[0,0,1],"target":[0,0,0],"zoom":2}]})"), "keyframe 0 has an unknown field \"zoom\"");
    EXPECT_EQ(parseError(R"({"orbit":{"axis":[0,0,0]}})"), "orbit \"axis\" has zero length");
    EXPECT_EQ(parseError(R"({"orbit":{"fov":180}})"), "orbit \"fov\" must be a finite number in [0.001, 179]");
    EXPECT_EQ(parseError(R"({"fly":{"from":[1,2,3],"to":[1,2,3]}})"), "fly \"from\" and \"to\" coincide, and there is no \"target\" to look at");
    EXPECT_EQ(parseError(R"({"zoom":{},"speed":3})"), "unknown path field \"speed\"");
    EXPECT_EQ(parseError(R"({"orbit":{},"interpolation":"cubic"})"), "\"interpolation\" must be \"catmull-rom\" or \"linear\"");
}

TEST(CameraPath, APathThroughItsTargetFailsAtThatFrame) {
    // The eye flies through the fixed target: the frame where they meet is named.
    const protocol::CameraPath path = parse(R"({"fly":{"from":[0,0,10],"to":[0,0,-10],"target":[0,0,0],"duration":2}})");
    auto s = protocol::samplePath(path, 3, protocol::Box3{}, 1.0);
    ASSERT_TRUE(std::holds_alternative<std::string>(s));
    EXPECT_EQ(std::get<std::string>(s), "the path's eye meets its target at t = 1 s (frame 1)");
    EXPECT_TRUE(std::holds_alternative<std::string>(protocol::samplePath(path, 0, protocol::Box3{}, 1.0)));
}

} // namespace
} // namespace glyphcast
