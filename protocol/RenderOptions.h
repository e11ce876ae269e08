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

// The colour map a scalar column is shown with (renderer/view/ColourMaps.h has the colours):
// viridis (sequential), coolwarm (diverging), categorical (the value's integer part).
enum class ColourMap { Viridis, Coolwarm, Categorical };
std::optional<ColourMap> parseColourMap(std::string_view name);  // viridis | coolwarm | categorical
std::string_view colourMapName(ColourMap map);

// When a session's frames get ambient occlusion (docs/RENDERING.md): never, its stills only (the
// frame sent once the camera rests), or every frame.
enum class AoMode { Off, Stills, Always };
std::optional<AoMode> parseAoMode(std::string_view name);  // off | stills | always
std::string_view aoModeName(AoMode mode);

// Which engine draws the frames (docs/RENDERING.md, "The CPU renderer"): the GL path (a GPU,
// with the occlusion culling), the CPU ray caster (a tree over the spheres, every core), or auto:
// cpu where the EGL device is a software rasteriser (Mesa llvmpipe), gl on a GPU. Both draw the
// same picture.
enum class RendererKind { Auto, Gl, Cpu };
std::optional<RendererKind> parseRendererKind(std::string_view name);  // auto | gl | cpu
std::string_view rendererKindName(RendererKind kind);

// A picture's file format: stills (the socket's and the HTTP API's), movie frames, the tools'
// output files. Not the wire's Codec (FrameHeader.h), which numbers how one streamed frame's
// bytes are coded and gets video codecs next; a still's bytes are a PNG or JPEG file either way.
enum class ImageFormat { Png, Jpeg, Exr };

std::optional<ImageFormat> parseImageFormat(std::string_view name);  // png | jpg | jpeg | exr
std::string_view imageExtension(ImageFormat format);                 // png, jpg, exr
std::string_view imageContentType(ImageFormat format);               // image/png, image/jpeg, image/x-exr

} // namespace glyphcast::protocol