#include "renderer/reference/RaySphere.h"

#include <gtest/gtest.h>

#include <cmath>

namespace glyphcast {
namespace {

TEST(RaySphere, HitsMissesAndInside) {
    const auto hit = reference::intersectSphere(glm::dvec3(0, 0, 5), glm::dvec3(0, 0, -1), 1.0);
    ASSERT_TRUE(hit);
    EXPECT_DOUBLE_EQ(hit->tNear, 4.0);
    EXPECT_DOUBLE_EQ(hit->tFar, 6.0);
    EXPECT_FALSE(reference::intersectSphere(glm::dvec3(0, 2, 5), glm::dvec3(0, 0, -1), 1.0));
    const auto inside = reference::intersectSphere(glm::dvec3(0, 0, 0.5), glm::dvec3(0, 0, -1), 1.0);
    ASSERT_TRUE(inside);
    EXPECT_DOUBLE_EQ(inside->tNear, -0.5);
    EXPECT_DOUBLE_EQ(inside->tFar, 1.5);
}

// The naive (b^2 - c) discriminant loses everything when the sphere is small against its
// distance; the Haines form keeps float results close to double ones.
TEST(RaySphere, FloatStaysAccurateForSmallDistantSpheres) {
    for (double distance : {1e2, 1e4, 1e5}) {
        const double r = 1.0;
        const glm::dvec3 f(0.3, 0.4, distance);
        const glm::dvec3 d = glm::normalize(glm::dvec3(-0.3, -0.4, -distance));
        const auto exact = reference::intersectSphere(f, d, r);
        const auto single = reference::intersectSphere(glm::vec3(f), glm::vec3(d), static_cast<float>(r));
        ASSERT_TRUE(exact && single) << distance;
        // Entry depth to float precision of the distance; the chord to a few ulps of it.
        EXPECT_NEAR(single->tNear, exact->tNear, distance * 4e-7) << distance;
        EXPECT_NEAR(single->tFar - single->tNear, exact->tFar - exact->tNear, distance * 1e-6 + 1e-4) << distance;
    }
}

TEST(RaySphere, GrazingRaysAreConsistent) {
    // Rays passing at 1 - eps of the radius still hit; at 1 + eps they miss; never NaN.
    for (double eps : {1e-3, 1e-5, 1e-7}) {
        const glm::dvec3 d(0, 0, -1);
        const auto in = reference::intersectSphere(glm::dvec3(1.0 - eps, 0, 10), d, 1.0);
        const auto out = reference::intersectSphere(glm::dvec3(1.0 + eps, 0, 10), d, 1.0);
        ASSERT_TRUE(in) << eps;
        EXPECT_FALSE(out) << eps;
        EXPECT_FALSE(std::isnan(in->tNear));
        EXPECT_NEAR(in->tNear, 10.0 - std::sqrt(2 * eps - eps * eps), 1e-9);
    }
    const auto tangent = reference::intersectSphere(glm::vec3(1, 0, 10), glm::vec3(0, 0, -1), 1.0f);
    ASSERT_TRUE(tangent);
    EXPECT_FLOAT_EQ(tangent->tNear, 10.0f);
}

} // namespace
} // namespace glyphcast
