#pragma once

#include "renderer/cpu/CastLook.h"
#include "renderer/cpu/Shading.h"
#include "renderer/cpu/SphereTree.h"
#include "renderer/data/ParticleSet.h"
#include "renderer/view/GBufferLayers.h"
#include "renderer/view/ViewParams.h"

#include <array>
#include <cstdint>
#include <vector>

namespace glyphcast::cpu {

// What a cast did, for FrameStats and the benchmarks.
struct CastStats {
    std::uint64_t tiles = 0, nodes = 0, leaves = 0, spheres = 0;  // tiles cast; nodes, leaves and spheres tested
    std::uint64_t hitPixels = 0;
    double ms = 0.0;
};

// The CPU renderer's frame (docs/RENDERING.md, "The CPU renderer"): one primary ray through each
// pixel centre, exactly the GL glyph pass's ray (its direction, the sphere's view-space centre,
// the cancellation-free quadratic, the near plane and the clip's caps, all in float), so the two
// engines draw the same picture. Rays go in tiles of 8 x 8 pixels down the SphereTree: a node is
// entered when its box meets the tile's frustum and lies nearer than the tile's farthest hit so
// far, nearest first, so a tile stops once its pixels are covered by nearer spheres than what is
// left. A leaf's spheres are tested only on the tile's rows and columns their bounds cover, eight
// rays at once. Ties (two spheres at one depth) go to the lower particle index, as the CPU
// reference draws them. Writes the G-buffer layers the GL shading pass reads; thread-safe for
// distinct outputs (each call uses threads of its own).
class RayCaster {
public:
    explicit RayCaster(unsigned threads = 0);  // 0: the machine's hardware threads
    unsigned threads() const { return threads_; }
    void setThreads(unsigned threads);

    // `normals`: also the view-space normals (what ambient occlusion reads). `out` is resized.
    // With `shade`, each tile's pixels are also shaded into `image` as they are written
    // (shadePixel: no highlight ring, which needs the pixels around; shadeLayers does it after).
    CastStats cast(const SphereTree& tree, const data::ParticleSet& set, const CastLook& look, const view::ViewParams& view, bool normals,
                   view::GBufferLayers& out, const ShadeSettings* shade = nullptr, view::Image* image = nullptr) const;

private:
    unsigned threads_;
};

} // namespace glyphcast::cpu
