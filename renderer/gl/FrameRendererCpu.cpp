// FrameRenderer's CPU engine (docs/RENDERING.md, "The CPU renderer"): no culling stages, no
// glyph lists; the scene's SphereTree ray cast into the G-buffer's layers on the host, uploaded
// into the GL G-buffer, and shaded by the same pass as a GL frame.

#include "renderer/gl/FrameParts.h"
#include "renderer/gl/FrameRenderer.h"
#include "renderer/cpu/Shading.h"
#include "renderer/view/ShadingModel.h"

#include <chrono>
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

} // namespace glyphcast::gl
