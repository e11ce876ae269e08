#pragma once

#include "renderer/view/ViewParams.h"

#include <epoxy/gl.h>

namespace glyphcast::gl {

// The uniforms of common.glsl for one program, looked up once. Render thread only.
class ViewUniforms {
public:
    ViewUniforms() = default;
    explicit ViewUniforms(GLuint program);
    void set(const view::ViewParams& view, float splatThresholdPx) const;

private:
    GLuint program_ = 0;
    GLint eyeHigh_ = -1, eyeLow_ = -1, rotation_ = -1, projScale_ = -1, viewport_ = -1, near_ = -1, splat_ = -1;
    GLint clipCount_ = -1, clipCap_ = -1, clipScene_ = -1, clipView_ = -1;
};

} // namespace glyphcast::gl