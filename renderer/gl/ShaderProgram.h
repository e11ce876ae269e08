#pragma once

#include "renderer/gl/GlObjects.h"

#include <string>
#include <string_view>
#include <vector>

namespace glyphcast::gl {

// The text of an embedded shader file (renderer/shaders/NAME); empty if there is none.
std::string_view embeddedShader(std::string_view fileName);

// The names of all embedded shader files.
std::vector<std::string> embeddedShaderNames();

// Compiles and links a program from embedded files, e.g. {"sphere.vert", "sphere.frag"}.
// `#include "x.glsl"` lines are replaced by embedded file x.glsl; `defines` go after #version.
// Throws GlError with the compiler log and the file name. Render thread only.
Program buildProgram(const std::vector<std::string>& files, const std::string& defines = {});

// Preprocessed source of one embedded file (what buildProgram compiles), for glslang checks.
std::string preprocessedShader(const std::string& file, const std::string& defines = {});

} // namespace glyphcast::gl