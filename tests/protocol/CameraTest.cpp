#include "protocol/Camera.h"
#include "protocol/CameraJson.h"

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
#include <glm/trigonometric.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace glyphcast {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

TEST(Camera, ValidCameraPasses) {
    protocol::Camera c;
    c.eye = {0, 0, 10};
    EXPECT_EQ(protocol::validateCamera(c), std::nullopt);
}

TEST(Camera, RejectsNonFiniteAndDegenerate) {
    protocol::Camera c;
    c.eye = {kNaN, 0, 1};
    EXPECT_EQ(protocol::validateCamera(c).value_or(""), "camera eye is not finite");
    c = protocol::Camera{};
    c.target = {0, kInf, 0};
    EXPECT_EQ(protocol::validateCamera(c).value_or(""), "camera target is not finite");
    c = protocol::Camera{};
    c.up = {0, 0, 0};
    EXPECT_EQ(protocol::validateCamera(c).value_or(""), "camera up vector has zero length");
    c = protocol::Camera{};
    c.up = {0, 0, 3};  // parallel to the view direction (eye at +z looking at the origin)
    EXPECT_EQ(protocol::validateCamera(c).value_or(""), "camera up vector is parallel to the view direction");
    c = protocol::Camera{};
    c.target = c.eye;
    EXPECT_EQ(protocol::validateCamera(c).value_or(""), "camera eye and target coincide");
    // Past float's range (or its normal range, for up) a value would reach a float conversion.
    for (double far : {1e150, 1e39, -1e31}) {
        c = protocol::Camera{};
        c.eye = {far, 0, 1};
        EXPECT_EQ(protocol::validateCamera(c).value_or(""), "camera eye is out of range (coordinates up to 1e30)") << far;
        c = protocol::Camera{};
        c.target = {0, far, 0};
        EXPECT_EQ(protocol::validateCamera(c).value_or(""), "camera target is out of range (coordinates up to 1e30)") << far;
    }
    c = protocol::Camera{};
    c.up = {0, 1e-160, 0};
    EXPECT_EQ(protocol::validateCamera(c).value_or(""), "camera up vector is too short (length under 1e-30)");
    c = protocol::Camera{};
    c.eye = {1e29, 0, 1e29};
    c.up = {0, 1e-20, 0};
    EXPECT_EQ(protocol::validateCamera(c), std::nullopt) << "large but in range";
    for (double fov : {0.0, 180.0, -5.0, 200.0, kNaN}) {
        c = protocol::Camera{};
        c.fovYDegrees = fov;
        EXPECT_EQ(protocol::validateCamera(c).value_or(""), "camera fov must be inside (0, 180) degrees") << fov;
    }
}

TEST(Camera, FarFromOriginWithSmallSeparationIsValid) {
    protocol::Camera c;
    c.eye = {1e7, 1e7, 1e7 + 5.0};
    c.target = {1e7, 1e7, 1e7};
    EXPECT_EQ(protocol::validateCamera(c), std::nullopt);
    const protocol::CameraFrame f = protocol::cameraFrame(c);
    EXPECT_NEAR(f.forward.z, -1.0, 1e-12);
}

TEST(Camera, ViewRotationIsOrthonormalAndLooksDownMinusZ) {
    protocol::Camera c;
    c.eye = {3, 4, 5};
    c.target = {-1, 0.5, 2};
    c.up = {0.1, 1, 0.2};
    const glm::dmat3 m = protocol::viewRotation(c);
    const glm::dmat3 identity = glm::transpose(m) * m;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) EXPECT_NEAR(identity[i][j], i == j ? 1.0 : 0.0, 1e-12);
    EXPECT_NEAR(glm::determinant(m), 1.0, 1e-12);
    const glm::dvec3 towardsTarget = m * glm::normalize(c.target - c.eye);
    EXPECT_NEAR(towardsTarget.z, -1.0, 1e-12);
}

TEST(Camera, NamedViewsSeeTheWholeBox) {
    const protocol::Box3 box{{-10, -2, -3}, {30, 8, 1}};
    for (protocol::ViewName v : {protocol::ViewName::Front, protocol::ViewName::Back, protocol::ViewName::Top, protocol::ViewName::Side, protocol::ViewName::Iso}) {
        for (double aspect : {0.5, 1.0, 2.0}) {
            const protocol::Camera c = protocol::namedView(v, box, aspect);
            ASSERT_EQ(protocol::validateCamera(c), std::nullopt);
            const glm::dmat3 m = protocol::viewRotation(c);
            const double tanY = std::tan(glm::radians(c.fovYDegrees) / 2), tanX = tanY * aspect;
            for (int i = 0; i < 8; ++i) {
                const glm::dvec3 p = m * (box.corner(i) - c.eye);
                ASSERT_LT(p.z, 0.0);
                EXPECT_LE(std::abs(p.x / -p.z), tanX * (1 + 1e-9)) << protocol::viewNameString(v) << " corner " << i;
                EXPECT_LE(std::abs(p.y / -p.z), tanY * (1 + 1e-9)) << protocol::viewNameString(v) << " corner " << i;
            }
        }
    }
}

TEST(Camera, ClipRangeEnclosesBoxAndStaysPositiveInside) {
    const protocol::Box3 box{{0, 0, 0}, {10, 10, 10}};
    protocol::Camera outside;
    outside.eye = {5, 5, 40};
    outside.target = {5, 5, 5};
    const protocol::ClipRange r = protocol::fitClipRange(outside, box);
    EXPECT_LE(r.nearPlane, 30.0);
    EXPECT_GT(r.nearPlane, 29.0);
    EXPECT_GE(r.farPlane, 40.0);

    protocol::Camera inside;
    inside.eye = {5, 5, 5};
    inside.target = {5, 5, 0};
    const protocol::ClipRange in = protocol::fitClipRange(inside, box);
    EXPECT_GT(in.nearPlane, 0.0);
    EXPECT_GE(in.nearPlane / in.farPlane, protocol::kMinNearFarRatio * 0.999);
    EXPECT_LT(in.nearPlane, 1e-3);
}

TEST(Camera, OrbitKeepsDistanceAndNeverFlipsOverThePole) {
    protocol::Camera c;
    c.eye = {0, 0, 10};
    protocol::Camera o = c;
    for (int i = 0; i < 36; ++i) {  // 360 degrees of pitch: straight over both poles
        o = protocol::orbit(o, 0.0, glm::radians(10.0));
        ASSERT_EQ(protocol::validateCamera(o), std::nullopt);
        EXPECT_NEAR(glm::length(o.eye - o.target), 10.0, 1e-9);
    }
    EXPECT_NEAR(glm::length(o.eye - c.eye), 0.0, 1e-9);
    EXPECT_NEAR(glm::dot(glm::normalize(o.up), glm::dvec3(0, 1, 0)), 1.0, 1e-9);
    const protocol::Camera d = protocol::dolly(c, 0.5);
    EXPECT_NEAR(glm::length(d.eye - d.target), 5.0, 1e-12);
}

TEST(CameraJson, RoundTrips) {
    protocol::Camera c;
    c.eye = {1.25, -2.5, 1e7 + 0.125};
    c.target = {0, 0.1, 1e7};
    c.up = {0, 0, 1};
    c.fovYDegrees = 42.5;
    c.up = {1, 0, 0};
    const auto parsed = protocol::parseCameraJson(protocol::cameraToJson(c));
    ASSERT_TRUE(std::holds_alternative<protocol::Camera>(parsed)) << std::get<protocol::CameraParseError>(parsed).message;
    const protocol::Camera& p = std::get<protocol::Camera>(parsed);
    EXPECT_EQ(p.eye, c.eye);
    EXPECT_EQ(p.target, c.target);
    EXPECT_EQ(p.up, c.up);
    EXPECT_EQ(p.fovYDegrees, c.fovYDegrees);
}

TEST(CameraJson, RejectsBadInputWithAReason) {
    struct Case {
        const char* text;
        const char* error;
    };
    const Case cases[] = {
        {"", "camera is not valid JSON"},
        {"[1,2,3]", "camera must be a JSON object"},
        {R"({"target":[0,0,0]})", "camera needs \"eye\""},
        {R"({"eye":[0,0,1]})", "camera needs \"target\""},
        {R"({"eye":[0,0],"target":[0,0,0]})", "camera field \"eye\" must be an array of 3 numbers"},
        {R"({"eye":[0,0,"1"],"target":[0,0,0]})", "camera field \"eye\" must be an array of 3 numbers"},
        {R"({"eye":[0,0,1],"target":[0,0,0],"zoom":2})", "unknown camera field \"zoom\""},
        {R"({"eye":[0,0,1],"target":[0,0,0],"fov":"wide"})", "camera field \"fov\" must be a number"},
        {R"({"eye":[0,0,1],"target":[0,0,0],"fov":180})", "camera fov must be inside (0, 180) degrees"},
        {R"({"eye":[0,0,1],"target":[0,0,1]})", "camera eye and target coincide"},
        {R"({"eye":[0,0,1],"target":[0,0,0],"up":[0,0,1]})", "camera up vector is parallel to the view direction"},
        {R"({"eye":[0,0,1e999],"target":[0,0,0]})", "camera"},
    };
    for (const Case& k : cases) {
        const auto r = protocol::parseCameraJson(k.text);
        ASSERT_TRUE(std::holds_alternative<protocol::CameraParseError>(r)) << k.text;
        EXPECT_NE(std::get<protocol::CameraParseError>(r).message.find(k.error), std::string::npos) << k.text << " -> " << std::get<protocol::CameraParseError>(r).message;
    }
}

} // namespace
} // namespace glyphcast
