// Subgroup helpers for passes that compact or count with ARB_shader_ballot (one global atomic a
// subgroup instead of one a lane: llvmpipe runs atomics lane by lane). Needs the extensions
// GL_ARB_shader_ballot and GL_ARB_gpu_shader_int64 enabled before the include.

uint lanesIn(uint64_t mask) {
    uvec2 m = unpackUint2x32(mask);
    return uint(bitCount(m.x) + bitCount(m.y));
}

// Whether this lane leads its subgroup (the lowest awake lane).
bool subgroupLeader() {
    uvec2 awake = unpackUint2x32(ballotARB(true));
    return gl_SubGroupInvocationARB == uint(awake.x != 0u ? findLSB(awake.x) : 32 + findLSB(awake.y));
}
