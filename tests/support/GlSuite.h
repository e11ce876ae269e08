#pragma once

#include "protocol/Camera.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"

#include <gtest/gtest.h>

#include <memory>

namespace glyphcast::test {

// A camera at `eye` looking at `target`, up +y.
inline protocol::Camera lookAt(glm::dvec3 eye, glm::dvec3 target, double fov = 30.0) {
    protocol::Camera c;
    c.eye = eye;
    c.target = target;
    c.fovYDegrees = fov;
    return c;
}

// A GL test suite: one EGL context (llvmpipe is enough) and one FrameRenderer for all its
// tests, made before the first and destroyed after the last (renderer first).
class GlSuite : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        context = std::make_unique<gl::EglContext>();
        renderer = std::make_unique<gl::FrameRenderer>();
    }
    static void TearDownTestSuite() {
        renderer.reset();
        context.reset();
    }

    static inline std::unique_ptr<gl::EglContext> context;
    static inline std::unique_ptr<gl::FrameRenderer> renderer;
};

} // namespace glyphcast::test
