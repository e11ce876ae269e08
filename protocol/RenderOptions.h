#pragma once

// The render options a client, the HTTP API and the tools name: one typed definition each,
// parsed once where the text comes in (messages, API requests, command lines) and carried as
// these types from there on. Their wire spellings are the ones below.

#include <optional>
#include <string_view>

namespace glyphcast::protocol {

// Which occlusion culling a frame uses (docs/RENDERING.md): none, cell (whole cells against
// the depth of last frame's owners), vertex (each glyph), both. Speed only: the image is the same.
enum class CullingMode { None, Cell, Vertex, Both };
// How cell boxes are tested: against the HZB in one compute dispatch, or one hardware
// occlusion query each.
enum class CellTestMethod { Hzb, OcclusionQueries };

std::optional<CullingMode> parseCullingMode(std::string_view name);  // none | cell | vertex | both
std::string_view cullingModeName(CullingMode mode);
std::optional<CellTestMethod> parseCellTestMethod(std::string_view name);  // hzb | queries
std::string_view cellTestMethodName(CellTestMethod method);

} // namespace glyphcast::protocol