#pragma once

#include "renderer/gl/GBuffer.h"

#include <mpi.h>

#include <cstdint>
#include <vector>

namespace glyphcast::dist {

// Sort-last compositing through IceT (the engine ParaView and VisIt use): every rank's G-buffer
// layers are merged by depth onto rank 0, which then shades the composite as its own frame
// (docs/DISTRIBUTED.md). What travels is what shading and picking need, not a shaded colour: a
// pixel's word, n.v, glyph id and rank (one RGBA float image with IceT's depth; the floats carry
// the words' bits untouched, IceT's z-buffer mode only copies them), and with ambient occlusion
// the normals (a second, 4-byte image on the same depth). The depth is mapped into IceT's order
// by toIceTDepth (DepthMap.h). Collective: every rank calls composite() for every frame.
class Compositor {
public:
    explicit Compositor(MPI_Comm comm);
    ~Compositor();
    Compositor(const Compositor&) = delete;
    Compositor& operator=(const Compositor&) = delete;

    struct Times {
        double packMs = 0, compositeMs = 0, unpackMs = 0;
        double icetCompositeMs = 0;  // IceT's own ICET_COMPOSITE_TIME
        std::uint64_t bytesSent = 0;  // IceT's ICET_BYTES_SENT
    };
    // Composites `layers` (this rank's G-buffer, GL row order) with every other rank's. On rank
    // 0 `layers` becomes the composite and `globalIds` (when given) each pixel's glyph as
    // (rank << 32) | (particle index + 1), 0 for the background; elsewhere both are left as
    // they are. `normals`: the layers hold normals, composited too.
    Times composite(gl::GBufferLayers& layers, std::vector<std::uint64_t>* globalIds);

private:
    MPI_Comm comm_;
    int rank_ = 0;
    void* communicator_ = nullptr;  // IceTCommunicator
    void* context_ = nullptr;       // IceTContext
    int width_ = 0, height_ = 0;
    std::vector<float> colour_, depth_;              // this rank's layers as IceT takes them
    std::vector<float> resultColour_, resultDepth_;  // rank 0: the first composite, while the normals' runs
    std::vector<std::uint32_t> bytes_;
};

// A 64-bit glyph id's parts.
inline int rankOfGlobalId(std::uint64_t id) { return static_cast<int>(id >> 32); }
inline std::uint32_t localIdOfGlobalId(std::uint64_t id) { return static_cast<std::uint32_t>(id); }

} // namespace glyphcast::dist
