#pragma once

// What glyphcast-bench accuracy's two parts share: AccuracyBench.cpp measures every knob on the
// first data set from one view; AccuracyAcross.cpp a few knobs on every data set from a near
// and a far view, and the frames a viewer sees while the camera moves.

#include "protocol/Camera.h"
#include "renderer/data/ParticleSet.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/gl/Scene.h"
#include "renderer/reference/ImageMetrics.h"
#include "renderer/view/Image.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace glyphcast::tools::knobs {

struct Row {
    std::string knob, setting;
    double renderMs = 0, encodeMs = 0;
    std::size_t bytes = 0;  // encoded frame, when encoded
    reference::ImageError error;
};

struct Rendered {
    double ms = 0;
    view::Image image;
};

// The same camera `frames` times after two warm-up frames (the culling modes then have last
// frame's owners, as while a viewer holds still or moves slowly); render plus read back.
Rendered timeRender(gl::FrameRenderer& renderer, gl::Scene& scene, const protocol::Camera& camera, int w, int h, const gl::FrameSettings& s, int frames);

// The settings of the full-quality reference: every glyph ray cast, nothing culled.
gl::FrameSettings referenceSettings();

inline std::string fmt(const char* format, double v) {
    char b[64];
    std::snprintf(b, sizeof b, format, v);
    return b;
}
inline std::string psnrText(double psnr) { return std::isinf(psnr) ? "exact" : fmt("%.1f", psnr); }

// One data set seen from one view: the rows of a few knobs, and those of a drag.
struct MotionRow {
    std::string stream;            // what the viewer is sent while the camera moves
    double renderMs = 0, encodeMs = 0;  // medians over the drag's frames
    std::size_t bytes = 0;         // the mean a frame (a video's key frame included)
    double psnr = 0, worstPsnr = 0, ssim = 0;  // against each frame's reference: median, worst, median
    double lastAgainstStill = 0;   // PSNR of the drag's last frame, as shown, against the still that follows
};
struct ViewCase {
    std::string data, view;
    double frontPx = 0;      // a typical glyph's width at the front of the set (near) or its centre (far)
    std::vector<Row> rows;   // knobs, against this view's reference
    std::vector<MotionRow> motion;
    double stillMs = 0, stillEncodeMs = 0;  // the still after the drag: render, PNG
    reference::ImageError still;            // the still against its reference
    // Pixels of the rendered drag frames (all of them) and of the still that differ from their
    // references, and of those the ones at the reference's depth: equal-depth ties, where the
    // draw order picks the sphere.
    std::size_t dragDiffering = 0, dragTies = 0, stillDiffering = 0, stillTies = 0;
};

struct AcrossOptions {
    int width = 1024, height = 768, frames = 5;
    double nearPx = 30, farPx = 1.0;  // a typical glyph's width in each view
    int dragFrames = 16;
    double dragStepDegrees = 2;
    bool knobs = true, motion = true;
};

// Every knob of the across table and the drag of each view, for one data set.
std::vector<ViewCase> measureAcross(const std::string& spec, const data::ParticleSet& set, const AcrossOptions& options);

// The view along `framed`'s direction at which a glyph of `radius` is `px` pixels wide (of
// `height`): at the front of the set's bounding sphere (`front`), else at its centre; never
// inside that sphere.
protocol::Camera glyphView(const protocol::Camera& framed, const protocol::Box3& sphereBounds, double radius, int height, double px, bool front);

// Frame time against PSNR: a panel for the first set's knobs (`first`, titled `firstTitle`) and
// one for each set of `cases` (near views filled, far ones hollow, the drags' streams as squares).
void writePlot(const std::string& path, const std::vector<Row>& first, const std::string& firstTitle, const std::vector<ViewCase>& cases,
               const std::string& title);

} // namespace glyphcast::tools::knobs
