#include "protocol/RenderOptions.h"

namespace glyphcast::protocol {

std::optional<CullingMode> parseCullingMode(std::string_view name) {
    if (name == "none") return CullingMode::None;
    if (name == "cell") return CullingMode::Cell;
    if (name == "vertex") return CullingMode::Vertex;
    if (name == "both") return CullingMode::Both;
    return std::nullopt;
}

std::string_view cullingModeName(CullingMode mode) {
    switch (mode) {
    case CullingMode::None: return "none";
    case CullingMode::Cell: return "cell";
    case CullingMode::Vertex: return "vertex";
    case CullingMode::Both: return "both";
    }
    return "both";
}

std::optional<CellTestMethod> parseCellTestMethod(std::string_view name) {
    if (name == "hzb") return CellTestMethod::Hzb;
    if (name == "queries") return CellTestMethod::OcclusionQueries;
    return std::nullopt;
}

std::string_view cellTestMethodName(CellTestMethod method) { return method == CellTestMethod::Hzb ? "hzb" : "queries"; }

std::optional<AoMode> parseAoMode(std::string_view name) {
    if (name == "off") return AoMode::Off;
    if (name == "stills") return AoMode::Stills;
    if (name == "always") return AoMode::Always;
    return std::nullopt;
}

std::string_view aoModeName(AoMode mode) { return mode == AoMode::Off ? "off" : mode == AoMode::Stills ? "stills" : "always"; }

std::optional<RendererKind> parseRendererKind(std::string_view name) {
    if (name == "auto") return RendererKind::Auto;
    if (name == "gl") return RendererKind::Gl;
    if (name == "cpu") return RendererKind::Cpu;
    return std::nullopt;
}

std::string_view rendererKindName(RendererKind kind) { return kind == RendererKind::Auto ? "auto" : kind == RendererKind::Gl ? "gl" : "cpu"; }

std::optional<ColourMap> parseColourMap(std::string_view name) {
    if (name == "viridis") return ColourMap::Viridis;
    if (name == "coolwarm") return ColourMap::Coolwarm;
    if (name == "categorical") return ColourMap::Categorical;
    return std::nullopt;
}

std::string_view colourMapName(ColourMap map) {
    switch (map) {
    case ColourMap::Viridis: return "viridis";
    case ColourMap::Coolwarm: return "coolwarm";
    case ColourMap::Categorical: return "categorical";
    }
    return "viridis";
}

std::optional<ImageFormat> parseImageFormat(std::string_view name) {
    if (name == "png") return ImageFormat::Png;
    if (name == "jpg" || name == "jpeg") return ImageFormat::Jpeg;
    if (name == "exr") return ImageFormat::Exr;
    return std::nullopt;
}

std::string_view imageExtension(ImageFormat format) {
    switch (format) {
    case ImageFormat::Png: return "png";
    case ImageFormat::Jpeg: return "jpg";
    case ImageFormat::Exr: return "exr";
    }
    return "png";
}

std::string_view imageContentType(ImageFormat format) {
    switch (format) {
    case ImageFormat::Png: return "image/png";
    case ImageFormat::Jpeg: return "image/jpeg";
    case ImageFormat::Exr: return "image/x-exr";
    }
    return "application/octet-stream";
}

} // namespace glyphcast::protocol