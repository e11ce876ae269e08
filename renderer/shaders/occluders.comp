// Copies the glyphs marked by owners.comp into the occluder list (next frame's depth pre-pass)
// and clears their marks.
layout(local_size_x = 128) in;
layout(std430, binding = 1) buffer Owners { uint owners[]; };
layout(std430, binding = 2) readonly buffer Glyphs { uint glyphs[]; };
layout(std430, binding = 3) writeonly buffer Occluders { uint occluders[]; };
layout(std430, binding = 4) buffer Command { uint vertexCount; uint instanceCount; uint firstVertex; uint baseInstance; };
uniform uint uCount;
uniform uint uFirst;  // first glyph of this dispatch (dispatches hold at most 65535 groups)

shared uint sKept, sBase;

void main() {
    uint i = uFirst + gl_GlobalInvocationID.x;
    uint lane = gl_LocalInvocationID.x;
    if (lane == 0u) sKept = 0u;
    barrier();
    bool keep = i < uCount && owners[i] != 0u;
    uint slot = 0u;
    if (keep) {
        owners[i] = 0u;
        slot = atomicAdd(sKept, 1u);
    }
    barrier();
    if (lane == 0u) sBase = atomicAdd(instanceCount, sKept);
    barrier();
    if (keep)
        for (uint w = 0u; w < 5u; ++w) occluders[5u * (sBase + slot) + w] = glyphs[5u * i + w];
}
