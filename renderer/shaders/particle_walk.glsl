// What the per-glyph passes that walk particles (cull.comp, fill.comp) share: the particle
// arrays of a GpuParticles bound in chunks (ParticleWalk binds them), the work items that
// cull_blocks.comp listed, and the owner bitset. Each pass runs a few workgroups on a CPU
// rasteriser (one an item on a GPU), each taking a contiguous run of the listed items: on
// llvmpipe a workgroup costs about 4.5 us before it does anything, more than most items' work,
// and a thread runs a whole workgroup before the next, so a run of neighbouring items keeps
// the glyphs a pass appends in the data's (spatial) order, which the rasteriser draws faster
// than items taken in turn (item k, k + 64, ...). A work item is at most one block of 128
// particles: one workgroup's lanes.
// Needs ballot.glsl's extensions.
#include "ballot.glsl"
layout(local_size_x = 128) in;

layout(std140, binding = 0) uniform TypeTable { vec4 typeColourRadius[256]; };
// float x, y, z a particle; or, with uQuantized, 16-bit x, y, z (3 halfwords, packed two a word)
// on the lattice of the particle's block: position = lo + offset * step, exact in float.
layout(std430, binding = 1) readonly buffer Positions { uint positionWords[]; };
layout(std430, binding = 2) readonly buffer TypeIds { uint typeWords[]; };
layout(std430, binding = 3) readonly buffer Radii { float radii[]; };
layout(std430, binding = 4) readonly buffer Colours { uint colours[]; };
layout(std430, binding = 5) readonly buffer Scalars { float scalars[]; };
layout(std430, binding = 6) readonly buffer Work { uvec4 work[]; };  // (first particle in the chunk, count, block, 0)
layout(std430, binding = 11) readonly buffer OwnerBits { uint ownerBits[]; };  // by particle index
layout(std430, binding = 12) readonly buffer Lattices { float lattices[]; };  // by block: lo.xyz, step.xyz
layout(std430, binding = 13) readonly buffer Listed { uint listedCount; uint listed[]; };  // indices into work[]

// Offsets of particle 0 of this chunk in each bound range (ranges start at aligned offsets).
uniform uint uPositionShift;  // floats, or halfwords when quantized
uniform uint uTypeShift;      // bytes
uniform uint uRadiusShift;    // floats
uniform uint uColourShift;    // words
uniform uint uScalarShift;    // floats
uniform bool uHasTypes, uHasRadii, uHasColours, uColourByScalar;
uniform uint uParticleBase;  // particle index of the chunk's particle 0
uniform bool uSkipOwners;
uniform bool uQuantized;
uniform uint uListedMax;  // the chunk's work items: the list can hold no more (a guard, not a limit)
// Types not drawn (a bit a type index, 256 of them): neither glyphs nor occluders.
uniform uvec4 uHiddenTypes[2];
uniform float uRadiusScale;  // particles' own radii times this (the type table's come scaled)

uint halfword(uint h) { return (positionWords[h >> 1u] >> ((h & 1u) * 16u)) & 0xffffu; }

vec3 particlePosition(uint i, uint block) {
    if (uQuantized) {
        uint h = uPositionShift + 3u * i;
        vec3 lo = vec3(lattices[6u * block], lattices[6u * block + 1u], lattices[6u * block + 2u]);
        vec3 step = vec3(lattices[6u * block + 3u], lattices[6u * block + 4u], lattices[6u * block + 5u]);
        return lo + vec3(uvec3(halfword(h), halfword(h + 1u), halfword(h + 2u))) * step;
    }
    uint w = uPositionShift + 3u * i;
    return uintBitsToFloat(uvec3(positionWords[w], positionWords[w + 1u], positionWords[w + 2u]));
}

uint particleType(uint i) {
    if (!uHasTypes) return 0u;
    uint b = uTypeShift + i;
    return (typeWords[b >> 2u] >> ((b & 3u) * 8u)) & 0xffu;
}

bool typeHidden(uint type) { return (uHiddenTypes[type >> 7u][(type >> 5u) & 3u] & (1u << (type & 31u))) != 0u; }

float particleRadius(uint i, uint type) { return uHasRadii ? radii[uRadiusShift + i] * uRadiusScale : typeColourRadius[type].w; }

// The glyph's word: its RGBA8 colour (own or its type's), or with uColourByScalar the bits of
// its column value, which the shading pass maps (the map and range are not needed here, so a
// change of either leaves the glyph lists, last frame's owners among them, as they are).
uint particleWord(uint i, uint type) {
    if (uColourByScalar) return floatBitsToUint(scalars[uScalarShift + i]);
    return uHasColours ? colours[uColourShift + i] : packUnorm4x8(vec4(typeColourRadius[type].rgb, 1.0));
}

bool isOwner(uint pid) { return uSkipOwners && (ownerBits[pid >> 5u] & (1u << (pid & 31u))) != 0u; }

// The listed items this workgroup walks, [first, end): the same for the whole workgroup, as
// ballots need.
uvec2 myItems() {
    uint listed = min(listedCount, uListedMax);
    uint per = (listed + gl_NumWorkGroups.x - 1u) / gl_NumWorkGroups.x;
    uint first = min(gl_WorkGroupID.x * per, listed);
    return uvec2(first, min(first + per, listed));
}
