#pragma once

// Eight float lanes and their masks: what the CPU ray caster's inner loops are written in. With
// AVX2 and FMA (the build turns them on for renderer/cpu where the build machine runs them,
// renderer/CMakeLists.txt) each is one ymm register; elsewhere a plain array the compiler
// vectorises as it can. Both give the same results lane for lane: every operation is one IEEE
// operation (fmadd is fused in both, through std::fma in the fallback).

#include <cmath>
#include <cstdint>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define GLYPHCAST_SIMD_AVX2 1
#endif

namespace glyphcast::cpu::simd {

#if GLYPHCAST_SIMD_AVX2

struct M8 {
    __m256 v;
};
struct F8 {
    __m256 v;
};
struct I8 {
    __m256i v;
};

inline F8 splat(float x) { return {_mm256_set1_ps(x)}; }
inline F8 load(const float* p) { return {_mm256_load_ps(p)}; }  // 32-byte aligned
inline F8 loadu(const float* p) { return {_mm256_loadu_ps(p)}; }
inline void store(float* p, F8 a) { _mm256_store_ps(p, a.v); }
inline F8 operator+(F8 a, F8 b) { return {_mm256_add_ps(a.v, b.v)}; }
inline F8 operator-(F8 a, F8 b) { return {_mm256_sub_ps(a.v, b.v)}; }
inline F8 operator*(F8 a, F8 b) { return {_mm256_mul_ps(a.v, b.v)}; }
inline F8 operator/(F8 a, F8 b) { return {_mm256_div_ps(a.v, b.v)}; }
inline F8 fmadd(F8 a, F8 b, F8 c) { return {_mm256_fmadd_ps(a.v, b.v, c.v)}; }  // a * b + c, one rounding
inline F8 sqrt(F8 a) { return {_mm256_sqrt_ps(a.v)}; }
inline F8 min(F8 a, F8 b) { return {_mm256_min_ps(a.v, b.v)}; }
inline F8 max(F8 a, F8 b) { return {_mm256_max_ps(a.v, b.v)}; }
inline M8 operator<(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ)}; }
inline M8 operator<=(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LE_OQ)}; }
inline M8 operator>(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ)}; }
inline M8 operator>=(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GE_OQ)}; }
inline M8 operator==(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_EQ_OQ)}; }
inline M8 operator&(M8 a, M8 b) { return {_mm256_and_ps(a.v, b.v)}; }
inline M8 operator|(M8 a, M8 b) { return {_mm256_or_ps(a.v, b.v)}; }
inline M8 andNot(M8 a, M8 b) { return {_mm256_andnot_ps(b.v, a.v)}; }  // a and not b
inline int bits(M8 m) { return _mm256_movemask_ps(m.v); }
inline bool any(M8 m) { return bits(m) != 0; }
inline F8 select(M8 m, F8 a, F8 b) { return {_mm256_blendv_ps(b.v, a.v, m.v)}; }  // m ? a : b
inline M8 laneMask(int lanes) {  // bit k of `lanes` sets lane k
    const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    return {_mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(lanes), bit), bit))};
}
inline I8 splatI(std::uint32_t x) { return {_mm256_set1_epi32(static_cast<int>(x))}; }
inline I8 loadI(const std::uint32_t* p) { return {_mm256_load_si256(reinterpret_cast<const __m256i*>(p))}; }
inline void storeI(std::uint32_t* p, I8 a) { _mm256_store_si256(reinterpret_cast<__m256i*>(p), a.v); }
inline I8 select(M8 m, I8 a, I8 b) { return {_mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(b.v), _mm256_castsi256_ps(a.v), m.v))}; }
inline M8 lessU(I8 a, I8 b) {  // unsigned a < b
    const __m256i flip = _mm256_set1_epi32(static_cast<int>(0x80000000u));
    return {_mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_xor_si256(b.v, flip), _mm256_xor_si256(a.v, flip)))};
}
inline float hmax(F8 a) {
    __m128 m = _mm_max_ps(_mm256_castps256_ps128(a.v), _mm256_extractf128_ps(a.v, 1));
    m = _mm_max_ps(m, _mm_movehl_ps(m, m));
    m = _mm_max_ss(m, _mm_shuffle_ps(m, m, 1));
    return _mm_cvtss_f32(m);
}

#else

// The fallback: the same operations lane by lane.
struct M8 {
    std::uint32_t v[8];
};
struct alignas(32) F8 {
    float v[8];
};
struct alignas(32) I8 {
    std::uint32_t v[8];
};

#define GLYPHCAST_LANES(expr)                                                                                                                        \
    for (int k = 0; k < 8; ++k) expr;

inline F8 splat(float x) {
    F8 r;
    GLYPHCAST_LANES(r.v[k] = x)
    return r;
}
inline F8 load(const float* p) {
    F8 r;
    GLYPHCAST_LANES(r.v[k] = p[k])
    return r;
}
inline F8 loadu(const float* p) { return load(p); }
inline void store(float* p, F8 a) { GLYPHCAST_LANES(p[k] = a.v[k]) }
#define GLYPHCAST_BINARY(op)                                                                                                                         \
    inline F8 operator op(F8 a, F8 b) {                                                                                                              \
        F8 r;                                                                                                                                        \
        GLYPHCAST_LANES(r.v[k] = a.v[k] op b.v[k])                                                                                                   \
        return r;                                                                                                                                    \
    }
GLYPHCAST_BINARY(+)
GLYPHCAST_BINARY(-)
GLYPHCAST_BINARY(*)
GLYPHCAST_BINARY(/)
#undef GLYPHCAST_BINARY
#define GLYPHCAST_COMPARE(op)                                                                                                                        \
    inline M8 operator op(F8 a, F8 b) {                                                                                                              \
        M8 r;                                                                                                                                        \
        GLYPHCAST_LANES(r.v[k] = a.v[k] op b.v[k] ? ~0u : 0u)                                                                                        \
        return r;                                                                                                                                    \
    }
GLYPHCAST_COMPARE(<)
GLYPHCAST_COMPARE(<=)
GLYPHCAST_COMPARE(>)
GLYPHCAST_COMPARE(>=)
GLYPHCAST_COMPARE(==)
#undef GLYPHCAST_COMPARE
inline F8 fmadd(F8 a, F8 b, F8 c) {
    F8 r;
    GLYPHCAST_LANES(r.v[k] = std::fma(a.v[k], b.v[k], c.v[k]))
    return r;
}
inline F8 sqrt(F8 a) {
    F8 r;
    GLYPHCAST_LANES(r.v[k] = std::sqrt(a.v[k]))
    return r;
}
// As minps/maxps: the second operand where either is NaN.
inline F8 min(F8 a, F8 b) {
    F8 r;
    GLYPHCAST_LANES(r.v[k] = a.v[k] < b.v[k] ? a.v[k] : b.v[k])
    return r;
}
inline F8 max(F8 a, F8 b) {
    F8 r;
    GLYPHCAST_LANES(r.v[k] = a.v[k] > b.v[k] ? a.v[k] : b.v[k])
    return r;
}
inline M8 operator&(M8 a, M8 b) {
    M8 r;
    GLYPHCAST_LANES(r.v[k] = a.v[k] & b.v[k])
    return r;
}
inline M8 operator|(M8 a, M8 b) {
    M8 r;
    GLYPHCAST_LANES(r.v[k] = a.v[k] | b.v[k])
    return r;
}
inline M8 andNot(M8 a, M8 b) {
    M8 r;
    GLYPHCAST_LANES(r.v[k] = a.v[k] & ~b.v[k])
    return r;
}
inline int bits(M8 m) {
    int b = 0;
    GLYPHCAST_LANES(b |= (m.v[k] ? 1 : 0) << k)
    return b;
}
inline bool any(M8 m) { return bits(m) != 0; }
inline F8 select(M8 m, F8 a, F8 b) {
    F8 r;
    GLYPHCAST_LANES(r.v[k] = m.v[k] ? a.v[k] : b.v[k])
    return r;
}
inline M8 laneMask(int lanes) {
    M8 r;
    GLYPHCAST_LANES(r.v[k] = (lanes >> k) & 1 ? ~0u : 0u)
    return r;
}
inline I8 splatI(std::uint32_t x) {
    I8 r;
    GLYPHCAST_LANES(r.v[k] = x)
    return r;
}
inline I8 loadI(const std::uint32_t* p) {
    I8 r;
    GLYPHCAST_LANES(r.v[k] = p[k])
    return r;
}
inline void storeI(std::uint32_t* p, I8 a) { GLYPHCAST_LANES(p[k] = a.v[k]) }
inline I8 select(M8 m, I8 a, I8 b) {
    I8 r;
    GLYPHCAST_LANES(r.v[k] = m.v[k] ? a.v[k] : b.v[k])
    return r;
}
inline M8 lessU(I8 a, I8 b) {
    M8 r;
    GLYPHCAST_LANES(r.v[k] = a.v[k] < b.v[k] ? ~0u : 0u)
    return r;
}
inline float hmax(F8 a) {
    float m = a.v[0];
    for (int k = 1; k < 8; ++k) m = a.v[k] > m ? a.v[k] : m;
    return m;
}
#undef GLYPHCAST_LANES

#endif

} // namespace glyphcast::cpu::simd
