// FrameRenderer's CPU engine (docs/RENDERING.md, "The CPU renderer"): no culling stages, no
// glyph lists; the scene's SphereTree ray cast into the G-buffer's layers on the host, uploaded
// into the GL G-buffer, and shaded by the same pass as a GL frame.

#include "renderer/gl/FrameParts.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/cpu/Shading.h"
#include "renderer/view/ShadingModel.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <stdexcept>

namespace glyphcast::gl {

FrameStats FrameRenderer::renderCpu(Scene& scene, const protocol::Camera& worldCamera, int width, int height, const FrameSettings& s, ViewHistory& h) {
    const auto wallStart = std::chrono::steady_clock::now();
    if (auto invalid = protocol::validateCamera(worldCamera)) throw std::invalid_argument(*invalid);
    if (width < 1 || height < 1) throw std::invalid_argument("frame size must be at least 1 x 1");
    // In the scene's own frame, in double until the eye is subtracted (as the GL path).
    protocol::Camera camera = worldCamera;
    camera.eye -= scene.origin();
    camera.target -= scene.origin();
    last_ = &h;
    // A ray cast frame carries nothing to the next: no owners, no history to keep valid.
    h.valid_ = false;
    h.occluderCount_ = 0;
    h.sceneId_ = scene.id();
    if (!gbuffer_ || gbuffer_->width() != width || gbuffer_->height() != height) gbuffer_ = std::make_unique<GBuffer>(width, height);
    gbuffer_->setNormals(s.ambientOcclusion);
    lastAoRadius_ = !s.ambientOcclusion ? 0.0f : s.aoRadius > 0.0f ? s.aoRadius : view::shading::kAoReachRadii * detail::typicalRadiusOf(scene);

    const ScalarColumn* column = columnOf(scene, s);
    const cpu::CastLook look = cpu::makeCastLook(scene.particles(), s.look, s.hiddenTypes, scene.maxRadius(), column ? column->hostValues() : nullptr);
    protocol::ClipRange clip = protocol::fitClipRange(camera, detail::frameBounds(scene).inflated(look.boxGrow));
    if (s.nearPlane > 0) clip.nearPlane = s.nearPlane;
    view_ = view::makeViewParams(camera, clip, width, height);
    view::setClip(view_, protocol::shifted(protocol::clipPlanes(s.clip), scene.origin()), camera);

    const cpu::SphereTree& tree = scene.ensureSphereTree(caster_.threads());
    lastOutline_ = s.cellOutline ? detail::cellEdges(scene, camera) : std::vector<glm::vec3>{};
    lastColumn_ = column;
    const DeferredShading::Settings shade = detail::shadeSettings(s, column, lastAoRadius_, lastOutline_);
    // Shading on the host where the frame needs nothing but shade.frag (on llvmpipe its pass costs
    // more than the cast at 1024 x 1024): as the tiles are written, or after them where the
    // highlight's ring reads the pixels around. Ambient occlusion and the outline read the
    // G-buffer on GL.
    hostFrame_ = !s.ambientOcclusion && !s.cellOutline;
    cpu::ShadeSettings hs;
    hs.background = shade.background;
    hs.column = shade.column;
    hs.map = shade.map;
    hs.range = shade.range;
    hs.highlight = shade.highlight;
    const bool ring = hs.highlight[0] != 0 || hs.highlight[1] != 0;
    const bool inTiles = hostFrame_ && !ring;
    const cpu::CastStats cast = caster_.cast(tree, scene.particles(), look, view_, s.ambientOcclusion, layers_, inTiles ? &hs : nullptr, &hostImage_);
    const auto castEnd = std::chrono::steady_clock::now();
    auto uploadEnd = castEnd;
    if (hostFrame_) {
        if (ring) cpu::shadeLayers(layers_, hs, hostImage_, caster_.threads());
    } else {
        gbuffer_->writeLayers(layers_);
        if (s.syncStages) glFinish();
        uploadEnd = std::chrono::steady_clock::now();
        shading_.run(*gbuffer_, view_, shade);
        glFinish();  // as the GL path's frame, which waits for its timestamps: the frame is done
    }

    FrameStats stats;
    const data::CellGrid& grid = scene.grid();
    stats.cells = grid.cells().size();
    stats.cellsNonEmpty = grid.nonEmptyCells();
    stats.particles = scene.particles().size();
    stats.tiles = cast.tiles;
    stats.treeNodes = cast.nodes;
    stats.treeLeaves = cast.leaves;
    stats.spheresTested = cast.spheres;
    // The stages that ran, in wall time: the cast ("glyphs", with the shading when it is done in
    // the tiles), the G-buffer's upload (none when shaded on the host; its own time with
    // syncStages, else what the driver took to accept it) and the shading.
    stats.gpuMs[static_cast<int>(Stage::Glyphs)] = cast.ms;
    const auto end = std::chrono::steady_clock::now();
    stats.gpuMs[static_cast<int>(Stage::Upload)] = std::chrono::duration<double, std::milli>(uploadEnd - castEnd).count();
    stats.gpuMs[static_cast<int>(Stage::Shading)] = std::chrono::duration<double, std::milli>(end - uploadEnd).count();
    stats.wallMs = std::chrono::duration<double, std::milli>(end - wallStart).count();
    stats.gpuTotalMs = stats.wallMs;
    return stats;
}


// A CPU frame shaded on the host (hostFrame_): its image and layers are on the host already.
view::Image FrameRenderer::readHostFrame(bool withDepth) const {
    view::Image image = hostImage_;
    if (withDepth) {  // as GBuffer::read: view distances, rows top-down, +inf where empty
        const int w = layers_.width, h = layers_.height;
        image.viewDepth.resize(layers_.depth.size());
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const std::size_t from = static_cast<std::size_t>(h - 1 - y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
                const float d = layers_.depth[from];
                image.viewDepth[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)] =
                    layers_.ids[from] != 0 && d > 0.0f ? view_.nearPlane / d : std::numeric_limits<float>::infinity();
            }
    }
    return image;
}

std::vector<std::uint32_t> FrameRenderer::hostIds() const {
    const int w = layers_.width, h = layers_.height;
    std::vector<std::uint32_t> ids(layers_.ids.size());
    for (int y = 0; y < h; ++y)
        std::copy_n(layers_.ids.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(h - 1 - y) * static_cast<std::size_t>(w)), w,
                    ids.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(y) * static_cast<std::size_t>(w)));
    return ids;
}

std::uint32_t FrameRenderer::hostIdAt(int x, int y) const {
    if (x < 0 || y < 0 || x >= layers_.width || y >= layers_.height) return 0;
    return layers_.ids[static_cast<std::size_t>(layers_.height - 1 - y) * static_cast<std::size_t>(layers_.width) + static_cast<std::size_t>(x)];
}

GBuffer* FrameRenderer::target() {
    if (hostFrame_ && gbuffer_) {
        gbuffer_->writeLayers(layers_);
        hostFrame_ = false;
    }
    return gbuffer_.get();
}

} // namespace glyphcast::gl
