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

} // namespace glyphcast::protocol