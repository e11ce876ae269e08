// Sets (uSet) or clears the owner bits of every glyph of a list, by particle index: keeps the
// bitset equal to the occluder list when that list is replaced.
layout(local_size_x = 128) in;
layout(std430, binding = 1) buffer OwnerBits { uint ownerBits[]; };
layout(std430, binding = 2) readonly buffer Glyphs { uint glyphs[]; };
uniform uint uCount;
uniform uint uFirst;
uniform bool uSet;

void main() {
    uint i = uFirst + gl_GlobalInvocationID.x;
    if (i >= uCount) return;
    uint pid = glyphs[6u * i + 5u];
    uint bit = 1u << (pid & 31u);
    if (uSet) atomicOr(ownerBits[pid >> 5u], bit);
    else atomicAnd(ownerBits[pid >> 5u], ~bit);
}
