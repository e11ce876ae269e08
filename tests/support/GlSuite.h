#pragma once

#include "renderer/gl/EglContext.h"
#include "renderer/gl/FrameRenderer.h"

#include <gtest/gtest.h>

#include <memory>

namespace glyphcast::test {

// A GL test suite: one EGL context (llvmpipe is enough) and one FrameRenderer for all its
// tests, made before the first and destroyed after the last (renderer first).
class GlSuite : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        context = std::make_unique<EglContext>();
        renderer = std::make_unique<FrameRenderer>();
    }
    static void TearDownTestSuite() {
        renderer.reset();
        context.reset();
    }

    static inline std::unique_ptr<EglContext> context;
    static inline std::unique_ptr<FrameRenderer> renderer;
};

} // namespace glyphcast::test
