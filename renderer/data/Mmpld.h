#pragma once

// MegaMol Particle List Data (MMPLD), versions 1.0 to 1.3.
//
// File: "MMPLD\0", uint16 version (100 + minor), uint32 frame count, float[6] data bounds,
// float[6] clip bounds, uint64 seek table (one offset per frame, plus one for the end of the
// last frame in files written by MegaMol), then the frames. All little-endian.
// Frame: [float timestamp, from 1.2 on; missing in many 1.3 files of older tools],
// uint32 list count, then the lists.
// List: uint8 vertex type, uint8 colour type, [float radius unless the vertex has one],
// [uint8[4] colour if colour type is none | float[2] intensity range for intensities],
// uint64 particle count, [float[6] list bounds, 1.3 only], particle data (vertex then colour,
// interleaved), [cluster info in some 1.1 files: uint32 count, uint64 bytes, bytes].

#include "renderer/data/ParticleSet.h"
#include "renderer/data/ParticleSource.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace glyphcast::data::mmpld {

enum class VertexType : std::uint8_t { None = 0, FloatXyz = 1, FloatXyzr = 2, ShortXyz = 3, DoubleXyz = 4 };
enum class ColourType : std::uint8_t {
    None = 0, Rgb8 = 1, Rgba8 = 2, FloatI = 3, FloatRgb = 4, FloatRgba = 5, UShortRgba = 6, DoubleI = 7
};

std::size_t vertexSize(VertexType t);  // 0 for an unknown type
std::size_t colourSize(ColourType t);
bool validVertexType(std::uint8_t t);
bool validColourType(std::uint8_t t);

// One particle list as stored: `data` is count * stride bytes, interleaved.
struct List {
    VertexType vertexType = VertexType::FloatXyz;
    ColourType colourType = ColourType::None;
    float globalRadius = 1.0f;
    glm::u8vec4 globalColour{255, 255, 255, 255};
    float intensityMin = 0.0f, intensityMax = 1.0f;
    std::uint64_t count = 0;
    float bounds[6] = {0, 0, 0, 0, 0, 0};
    std::vector<std::uint8_t> data;
    std::size_t stride() const { return vertexSize(vertexType) + colourSize(colourType); }
};

struct Frame {
    float timestamp = 0.0f;
    std::vector<List> lists;
};

struct WriteOptions {
    std::uint16_t version = 103;
    bool timestamps = true;         // 1.2+ only; false imitates older tools' 1.3 files
    bool endOffsetInSeekTable = true;
};

// Writes frames to `path`; throws DataError when the file cannot be written.
void write(const std::string& path, const std::vector<Frame>& frames, const WriteOptions& options = {});

// Converts a ParticleSet into one list per type (float xyz or xyzr; global colour, rgba8, or
// float intensity when it has an attribute).
Frame frameFromParticles(const ParticleSet& set);

// Opens and indexes an MMPLD file. Throws DataError.
std::unique_ptr<ParticleSource> open(const std::string& path);

} // namespace glyphcast::data::mmpld