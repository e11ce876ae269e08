#pragma once

// One frame's FrameStats as the tools report them: a JSON object (glyphcast-bench --json,
// glyphcast-render --stats-json) and a one-line summary (glyphcast-render --path).

#include "renderer/gl/FrameRenderer.h"

#include <cstdio>
#include <ostream>
#include <string>

namespace glyphcast::tools {

inline void writeFrameStatsJson(std::ostream& out, const gl::FrameStats& s) {
    out << "{\"frame_ms\": " << s.wallMs << ", \"cells_visible\": " << s.cellsVisible << ", \"cells_visible_percent\": " << s.cellsVisiblePercent()
        << ", \"cells_non_empty\": " << s.cellsNonEmpty << ", \"glyphs_drawn\": " << s.glyphsDrawn() << ", \"owners_drawn_first\": " << s.ownersDrawn
        << ", \"glyphs_ray_cast\": " << s.rayCast << ", \"glyphs_splatted\": " << s.splatted << ", \"culled_by_cell\": " << s.culledByCell
        << ", \"culled_by_hzb\": " << s.culledByHzb << ", \"culled_in_whole_blocks\": " << s.culledByBlock << ", \"culled_by_view\": " << s.culledByView
        << ", \"culled_by_clip\": " << s.culledByClip << ", \"cells_clipped\": " << s.cellsClipped
        << ", \"occluders\": " << s.occluders << ", \"fill_particles\": " << s.fillParticles << ", \"fillers\": " << s.fillers
        << ", \"filled_pixels\": " << s.filledPixels << ", \"second_round\": " << s.secondRound << ", \"batches\": " << s.batches
        << ", \"renderer\": \"" << (s.tiles ? "cpu" : "gl") << "\", \"tiles\": " << s.tiles << ", \"tree_nodes\": " << s.treeNodes << ", \"tree_leaves\": " << s.treeLeaves
        << ", \"spheres_tested\": " << s.spheresTested << ", \"gpu_ms\": {";
    for (int i = 0; i < static_cast<int>(gl::Stage::Count); ++i)
        out << (i ? ", " : "") << "\"" << gl::stageName(static_cast<gl::Stage>(i)) << "\": " << s.gpuMs[static_cast<std::size_t>(i)];
    out << "}}";
}

// "cells 1328 (39.3%), owners 41210, drew 55289 (...)": what a path's frame did, on one line (a
// CPU renderer's frame: "ray cast 16384 tiles, ...").
inline std::string frameStatsLine(const gl::FrameStats& s) {
    char line[320];
    if (s.tiles) {
        std::snprintf(line, sizeof line, "ray cast %llu tiles, %llu tree nodes and %llu leaves entered, %llu spheres tested, %.1f ms",
                      static_cast<unsigned long long>(s.tiles), static_cast<unsigned long long>(s.treeNodes), static_cast<unsigned long long>(s.treeLeaves),
                      static_cast<unsigned long long>(s.spheresTested), s.wallMs);
        return line;
    }
    std::snprintf(line, sizeof line, "cells %zu (%.1f%%), owners first %llu, drew %llu (%llu ray cast, %llu splatted), culled %llu by cell, %llu by HZB, %.1f ms",
                  s.cellsVisible, s.cellsVisiblePercent(), static_cast<unsigned long long>(s.ownersDrawn), static_cast<unsigned long long>(s.glyphsDrawn()),
                  static_cast<unsigned long long>(s.rayCast), static_cast<unsigned long long>(s.splatted), static_cast<unsigned long long>(s.culledByCell),
                  static_cast<unsigned long long>(s.culledByHzb), s.wallMs);
    return line;
}

} // namespace glyphcast::tools