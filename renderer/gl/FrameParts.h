#pragma once

// What both of FrameRenderer's engines (the GL path, FrameRenderer.cpp; the CPU ray caster,
// FrameRendererCpu.cpp) share between a frame's drawing and its shading. Internal to
// renderer/gl.

#include "renderer/gl/DeferredShading.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/Scene.h"

#include <glm/vec3.hpp>

#include <vector>

namespace glyphcast::gl::detail {

// The shading pass's settings for a frame coloured by `column` (null: the particles' colours).
DeferredShading::Settings shadeSettings(const FrameSettings& s, const ScalarColumn* column, float aoRadius, const std::vector<glm::vec3>& outline);
// The bounds a frame's projection and outline fit: the scene's, or where it is one rank's part of
// a bigger set, the whole set's (data::WholeSetFacts), so every part is drawn alike. The same for
// the typical radius the occlusion's reach is measured in.
const protocol::Box3& frameBounds(const Scene& scene);
float typicalRadiusOf(const Scene& scene);
// The 12 edges of the scene's simulation cell (the file's, else its spheres' bounds) as vertex
// pairs relative to the eye (`camera` in the scene's frame), subtracted in double.
std::vector<glm::vec3> cellEdges(const Scene& scene, const protocol::Camera& camera);

} // namespace glyphcast::gl::detail
