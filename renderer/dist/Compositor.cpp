#include "renderer/dist/Compositor.h"

#include "renderer/dist/DepthMap.h"

#include <IceT.h>
#include <IceTMPI.h>

#include <bit>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace glyphcast::dist {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

IceTContext asContext(void* p) { return static_cast<IceTContext>(p); }

void checkIceT(const char* what) {
    if (const IceTEnum e = icetGetError(); e != ICET_NO_ERROR)
        throw std::runtime_error(std::string("IceT failed to ") + what + " (error 0x" + std::to_string(static_cast<unsigned>(e)) + ")");
}

} // namespace

Compositor::Compositor(MPI_Comm comm) : comm_(comm) {
    MPI_Comm_rank(comm_, &rank_);
    IceTCommunicator c = icetCreateMPICommunicator(comm_);
    communicator_ = c;
    context_ = icetCreateContext(c);
    icetSetContext(asContext(context_));
    icetDiagnostics(ICET_DIAG_ERRORS | ICET_DIAG_ALL_NODES);
    icetCompositeMode(ICET_COMPOSITE_MODE_Z_BUFFER);
    icetSetDepthFormat(ICET_IMAGE_DEPTH_FLOAT);
    icetStrategy(ICET_STRATEGY_SEQUENTIAL);  // one tile: the single-image strategy does the work
    icetSingleImageStrategy(ICET_SINGLE_IMAGE_STRATEGY_AUTOMATIC);
    // The composite keeps its depth (shading, ambient occlusion and picking read it).
    icetDisable(ICET_COMPOSITE_ONE_BUFFER);
    icetDisable(ICET_FLOATING_VIEWPORT);
    icetDisable(ICET_CORRECT_COLORED_BACKGROUND);
    icetEnable(ICET_COLLECT_IMAGES);
    // The buffers are given in screen space: an identity projection over the whole screen.
    icetBoundingBoxd(-1.0, 1.0, -1.0, 1.0, -1.0, 1.0);
    checkIceT("set up its context");
}

Compositor::~Compositor() {
    icetDestroyContext(asContext(context_));
    icetDestroyMPICommunicator(static_cast<IceTCommunicator>(communicator_));
}

Compositor::Times Compositor::composite(gl::GBufferLayers& layers, std::vector<std::uint64_t>* globalIds) {
    Times t;
    icetSetContext(asContext(context_));
    const int w = layers.width, h = layers.height;
    if (w != width_ || h != height_) {
        icetResetTiles();
        icetAddTile(0, 0, w, h, 0);
        icetPhysicalRenderSize(w, h);
        width_ = w;
        height_ = h;
    }
    const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    auto t0 = Clock::now();
    colour_.resize(pixels * 4);
    depth_.resize(pixels);
    const auto rankBits = static_cast<std::uint32_t>(rank_);
    for (std::size_t i = 0; i < pixels; ++i) {
        colour_[4 * i + 0] = std::bit_cast<float>(layers.words[i]);
        colour_[4 * i + 1] = std::bit_cast<float>(layers.nDotV[i]);
        colour_[4 * i + 2] = std::bit_cast<float>(layers.ids[i]);
        colour_[4 * i + 3] = std::bit_cast<float>(rankBits);
        depth_[i] = layers.ids[i] != 0 ? toIceTDepth(layers.depth[i]) : 1.0f;
    }
    t.packMs = msSince(t0);
    const IceTDouble identity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    const IceTFloat background[4] = {0, 0, 0, 0};
    t0 = Clock::now();
    icetSetColorFormat(ICET_IMAGE_COLOR_RGBA_FLOAT);
    const IceTImage image = icetCompositeImage(colour_.data(), depth_.data(), nullptr, identity, identity, background);
    checkIceT("composite the frame");
    IceTDouble seconds = 0;
    icetGetDoublev(ICET_COMPOSITE_TIME, &seconds);
    t.icetCompositeMs = seconds * 1e3;
    IceTInt sent = 0;
    icetGetIntegerv(ICET_BYTES_SENT, &sent);
    t.bytesSent = static_cast<std::uint64_t>(sent);
    // The normals on the same depth: ties between ranks break the same way in both images.
    IceTImage normals = image;
    if (!layers.normals.empty()) {
        // Copied out first: the next composite reuses IceT's buffers. The normals travel on this
        // rank's own depth again (depth_, as mapped above).
        if (rank_ == 0) {
            resultColour_.assign(icetImageGetColorcf(image), icetImageGetColorcf(image) + pixels * 4);
            resultDepth_.assign(icetImageGetDepthcf(image), icetImageGetDepthcf(image) + pixels);
        }
        icetSetColorFormat(ICET_IMAGE_COLOR_RGBA_UBYTE);
        normals = icetCompositeImage(layers.normals.data(), depth_.data(), nullptr, identity, identity, background);
        checkIceT("composite the normals");
        icetGetDoublev(ICET_COMPOSITE_TIME, &seconds);
        t.icetCompositeMs += seconds * 1e3;
        icetGetIntegerv(ICET_BYTES_SENT, &sent);
        t.bytesSent += static_cast<std::uint64_t>(sent);
    }
    t.compositeMs = msSince(t0);
    if (rank_ != 0) return t;

    t0 = Clock::now();
    const float* c = layers.normals.empty() ? icetImageGetColorcf(image) : resultColour_.data();
    const float* d = layers.normals.empty() ? icetImageGetDepthcf(image) : resultDepth_.data();
    if (globalIds) globalIds->resize(pixels);
    for (std::size_t i = 0; i < pixels; ++i) {
        const bool glyph = d[i] < 1.0f;
        layers.words[i] = glyph ? std::bit_cast<std::uint32_t>(c[4 * i + 0]) : 0u;
        layers.nDotV[i] = glyph ? std::bit_cast<std::uint32_t>(c[4 * i + 1]) : 0u;
        const std::uint32_t id = glyph ? std::bit_cast<std::uint32_t>(c[4 * i + 2]) : 0u;
        layers.ids[i] = id;
        layers.depth[i] = fromIceTDepth(d[i]);
        if (globalIds) (*globalIds)[i] = id ? (std::uint64_t{std::bit_cast<std::uint32_t>(c[4 * i + 3])} << 32) | id : 0;
    }
    if (!layers.normals.empty()) {
        const IceTUByte* n = icetImageGetColorcub(normals);
        std::memcpy(layers.normals.data(), n, pixels * 4);
    }
    t.unpackMs = msSince(t0);
    return t;
}

} // namespace glyphcast::dist
