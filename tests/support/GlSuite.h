#pragma once

#include "protocol/Camera.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <string>

namespace glyphcast::test {

// A camera at `eye` looking at `target`, up +y.
inline protocol::Camera lookAt(glm::dvec3 eye, glm::dvec3 target, double fov = 30.0) {
    protocol::Camera c;
    c.eye = eye;
    c.target = target;
    c.fovYDegrees = fov;
    return c;
}

// The engine the GL suites' renderer draws with: GLYPHCAST_TEST_RENDERER=cpu runs them on the
// CPU renderer (ctest's "cpu." tests), else the GL path. Both must draw the same pictures;
// what only the GL path has (culling statistics, splats) is checked on it alone (cpuEngine()).
inline protocol::RendererKind testEngine() {
    const char* e = std::getenv("GLYPHCAST_TEST_RENDERER");
    return e && std::string(e) == "cpu" ? protocol::RendererKind::Cpu : protocol::RendererKind::Gl;
}
inline bool cpuEngine() { return testEngine() == protocol::RendererKind::Cpu; }

// A GL test suite: one EGL context (llvmpipe is enough) and one FrameRenderer for all its
// tests, made before the first and destroyed after the last (renderer first).
class GlSuite : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        context = std::make_unique<gl::EglContext>();
        renderer = std::make_unique<gl::FrameRenderer>(testEngine());
    }
    static void TearDownTestSuite() {
        renderer.reset();
        context.reset();
    }

    static inline std::unique_ptr<gl::EglContext> context;
    static inline std::unique_ptr<gl::FrameRenderer> renderer;
};

} // namespace glyphcast::test
