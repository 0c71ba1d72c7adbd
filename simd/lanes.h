// Lane types: one vocabulary (select, any, none, sqrt, ...) for `float` and for xsimd batches.
#pragma once

#include <immintrin.h>
#include <xsimd/xsimd.hpp>

#include <cstdint>
#include <cstring>
#include <type_traits>

#include "simd/isa_namespace.h"

namespace rt::simd {
RT_ISA_BEGIN

/// A SIMD register of floats for architecture `Arch` (xsimd 8.1 arch tag).
template <class Arch>
using Batch = xsimd::batch<float, Arch>;

namespace detail {
template <class Float>
struct LaneTraits;

template <>
struct LaneTraits<float> {
    using Mask = bool;
    using Int = std::int32_t;
    using UInt = std::uint32_t;
    static constexpr int size = 1;
};

template <class Arch>
struct LaneTraits<xsimd::batch<float, Arch>> {
    using Mask = xsimd::batch_bool<float, Arch>;
    using Int = xsimd::batch<std::int32_t, Arch>;
    using UInt = xsimd::batch<std::uint32_t, Arch>;
    static constexpr int size = int(xsimd::batch<float, Arch>::size);
};
}  // namespace detail

/// Mask of a lane type: `bool` for `float`, `batch_bool` for a batch.
template <class Float>
using Mask = typename detail::LaneTraits<Float>::Mask;
/// 32-bit signed integers with the same lane count as `Float`.
template <class Float>
using Int = typename detail::LaneTraits<Float>::Int;
/// 32-bit unsigned integers with the same lane count as `Float`.
template <class Float>
using UInt = typename detail::LaneTraits<Float>::UInt;
/// Number of lanes (rays) in `Float`.
template <class Float>
inline constexpr int lanes = detail::LaneTraits<Float>::size;

template <class Float>
inline constexpr bool is_scalar = std::is_same_v<Float, float>;

// ---- float (width 1): the same names the batch overloads below provide ----------------

[[nodiscard]] inline float select(bool m, float a, float b) { return m ? a : b; }
[[nodiscard]] inline std::int32_t select(bool m, std::int32_t a, std::int32_t b) { return m ? a : b; }
[[nodiscard]] inline std::uint32_t select(bool m, std::uint32_t a, std::uint32_t b) { return m ? a : b; }
[[nodiscard]] inline bool select(bool m, bool a, bool b) { return m ? a : b; }
[[nodiscard]] inline bool any(bool m) { return m; }
[[nodiscard]] inline bool all(bool m) { return m; }
[[nodiscard]] inline bool none(bool m) { return !m; }
[[nodiscard]] inline float sqrt(float x) { return __builtin_sqrtf(x); }
/// Bit mask of the lanes set in `m` (bit i = lane i).
[[nodiscard]] inline std::uint32_t bitmask(bool m) { return m ? 1u : 0u; }
[[nodiscard]] inline float as_float(std::int32_t i) { float f; std::memcpy(&f, &i, 4); return f; }
[[nodiscard]] inline std::int32_t as_int(float f) { std::int32_t i; std::memcpy(&i, &f, 4); return i; }
[[nodiscard]] inline std::uint32_t as_uint(std::int32_t i) { return std::uint32_t(i); }
[[nodiscard]] inline std::int32_t as_int(std::uint32_t u) { return std::int32_t(u); }
[[nodiscard]] inline float to_float(std::int32_t i) { return float(i); }
/// Truncation toward zero, as cvttps2dq.
[[nodiscard]] inline std::int32_t to_int(float f) { return std::int32_t(f); }
/// A mask computed on integer lanes as the mask of the float lanes (identity at width 1).
template <class Float>
[[nodiscard]] inline auto float_mask(const bool& m) { return m; }
/// `m` as the mask of the integer lane type (identity at width 1).
[[nodiscard]] inline bool int_mask(bool m) { return m; }
[[nodiscard]] inline float lane(float x, int) { return x; }
[[nodiscard]] inline std::int32_t lane(std::int32_t x, int) { return x; }
[[nodiscard]] inline bool lane(bool x, int) { return x; }

// ---- batches ---------------------------------------------------------------------------

template <class T, class A>
[[nodiscard]] inline xsimd::batch<T, A> select(const xsimd::batch_bool<T, A>& m, const xsimd::batch<T, A>& a,
                                               const xsimd::batch<T, A>& b) {
    return xsimd::select(m, a, b);
}
/// Integer select under a float mask (lanes line up: both are 32-bit).
template <class A>
[[nodiscard]] inline xsimd::batch<std::int32_t, A> select(const xsimd::batch_bool<float, A>& m,
                                                          const xsimd::batch<std::int32_t, A>& a,
                                                          const xsimd::batch<std::int32_t, A>& b) {
    return xsimd::select(xsimd::bool_cast(m), a, b);
}
template <class A>
[[nodiscard]] inline xsimd::batch<std::uint32_t, A> select(const xsimd::batch_bool<float, A>& m,
                                                           const xsimd::batch<std::uint32_t, A>& a,
                                                           const xsimd::batch<std::uint32_t, A>& b) {
    return xsimd::bitwise_cast<xsimd::batch<std::uint32_t, A>>(
        xsimd::select(xsimd::bool_cast(m), xsimd::bitwise_cast<xsimd::batch<std::int32_t, A>>(a),
                      xsimd::bitwise_cast<xsimd::batch<std::int32_t, A>>(b)));
}
/// Mask select: lanes of `a` where `m`, else lanes of `b`.
template <class A>
[[nodiscard]] inline xsimd::batch_bool<float, A> select(const xsimd::batch_bool<float, A>& m,
                                                        const xsimd::batch_bool<float, A>& a,
                                                        const xsimd::batch_bool<float, A>& b) {
    return (m && a) || (!m && b);
}
template <class A>
[[nodiscard]] inline bool any(const xsimd::batch_bool<float, A>& m) { return xsimd::any(m); }
template <class A>
[[nodiscard]] inline bool all(const xsimd::batch_bool<float, A>& m) { return xsimd::all(m); }
template <class A>
[[nodiscard]] inline bool none(const xsimd::batch_bool<float, A>& m) { return !xsimd::any(m); }
template <class A>
[[nodiscard]] inline xsimd::batch<float, A> sqrt(const xsimd::batch<float, A>& x) { return xsimd::sqrt(x); }

/// Bit mask of the lanes set in `m` (bit i = lane i). xsimd 8.1 has no `mask()`: movmskps on
/// SSE and AVX; on AVX-512 the batch_bool already is a __mmask16.
template <class A>
[[nodiscard]] inline std::uint32_t bitmask(const xsimd::batch_bool<float, A>& m) {
    if constexpr (std::is_base_of_v<xsimd::avx512f, A>) {
        return std::uint32_t(__mmask16(m));
    } else if constexpr (std::is_base_of_v<xsimd::avx, A>) {
        return std::uint32_t(_mm256_movemask_ps(m));
    } else {
        return std::uint32_t(_mm_movemask_ps(m));
    }
}
template <class A>
[[nodiscard]] inline xsimd::batch<float, A> as_float(const xsimd::batch<std::int32_t, A>& i) {
    return xsimd::bitwise_cast<xsimd::batch<float, A>>(i);
}
template <class A>
[[nodiscard]] inline xsimd::batch<std::int32_t, A> as_int(const xsimd::batch<float, A>& f) {
    return xsimd::bitwise_cast<xsimd::batch<std::int32_t, A>>(f);
}
template <class A>
[[nodiscard]] inline xsimd::batch<std::int32_t, A> as_int(const xsimd::batch<std::uint32_t, A>& u) {
    return xsimd::bitwise_cast<xsimd::batch<std::int32_t, A>>(u);
}
template <class A>
[[nodiscard]] inline xsimd::batch<std::uint32_t, A> as_uint(const xsimd::batch<std::int32_t, A>& i) {
    return xsimd::bitwise_cast<xsimd::batch<std::uint32_t, A>>(i);
}
template <class A>
[[nodiscard]] inline xsimd::batch<float, A> to_float(const xsimd::batch<std::int32_t, A>& i) {
    return xsimd::to_float(i);
}
template <class A>
[[nodiscard]] inline xsimd::batch<std::int32_t, A> to_int(const xsimd::batch<float, A>& f) {
    return xsimd::to_int(f);
}
template <class Float, class A>
[[nodiscard]] inline xsimd::batch_bool<float, A> float_mask(const xsimd::batch_bool<std::int32_t, A>& m) {
    return xsimd::bool_cast(m);
}
template <class A>
[[nodiscard]] inline xsimd::batch_bool<std::int32_t, A> int_mask(const xsimd::batch_bool<float, A>& m) {
    return xsimd::bool_cast(m);
}
/// Lane `i` of a batch (for stores to scalar sinks such as the film; not for hot loops).
template <class T, class A>
[[nodiscard]] inline T lane(const xsimd::batch<T, A>& x, int i) {
    alignas(64) T v[xsimd::batch<T, A>::size];
    x.store_aligned(v);
    return v[i];
}
template <class A>
[[nodiscard]] inline bool lane(const xsimd::batch_bool<float, A>& m, int i) { return (bitmask(m) >> i) & 1u; }

// ---- shared by both widths: written once so every width rounds the same way ---------------

/// min/max with one NaN rule for every width: `a < b ? a : b` (returns b if either is NaN).
template <class Float>
[[nodiscard]] inline Float min(const Float& a, const Float& b) { return simd::select(a < b, a, b); }
template <class Float>
[[nodiscard]] inline Float max(const Float& a, const Float& b) { return simd::select(a > b, a, b); }
template <class Float>
[[nodiscard]] inline Float abs(const Float& x) { return simd::select(x < Float(0.f), -x, x); }

/// Lane i set for i < n (n may exceed the lane count): the active mask of a partial packet.
template <class Float>
[[nodiscard]] inline Mask<Float> first_lanes(int n) {
    if constexpr (is_scalar<Float>) {
        return n > 0;
    } else {
        constexpr int w = lanes<Float>;
        alignas(64) float idx[w];
        for (int i = 0; i < w; ++i) idx[i] = float(i);
        return Float::load_aligned(idx) < Float(float(n));
    }
}

/// Load `lanes<Float>` floats from `p` (aligned to the lane width).
template <class Float>
[[nodiscard]] inline Float load(const float* p) {
    if constexpr (is_scalar<Float>) return *p; else return Float::load_aligned(p);
}
template <class Float>
[[nodiscard]] inline Int<Float> load(const std::int32_t* p) {
    if constexpr (is_scalar<Float>) return *p; else return Int<Float>::load_aligned(p);
}
template <class Float>
inline void store(float* p, const Float& x) {
    if constexpr (is_scalar<Float>) *p = x; else x.store_aligned(p);
}
template <class Float>
inline void store(std::int32_t* p, const Int<Float>& x) {
    if constexpr (is_scalar<Float>) *p = x; else x.store_aligned(p);
}
/// Store only the lanes in `active`; the others keep what memory held.
template <class Float>
inline void store(float* p, const Float& x, const Mask<Float>& active) {
    store<Float>(p, simd::select(active, x, load<Float>(p)));
}
template <class Float>
inline void store(std::int32_t* p, const Int<Float>& x, const Mask<Float>& active) {
    store<Float>(p, simd::select(active, x, load<Float>(p)));
}

/// Loads min(lanes, 8) floats from `p` (aligned to 16 bytes times that count); an AVX-512
/// register gets zeros in lanes 8..15 (a 256-bit load zero-extends: measured 10-15% faster in
/// the single-ray walk than a masked 512-bit load). For the 8-wide rows of BVH nodes and leaf groups.
template <class Float>
[[nodiscard]] inline Float load_row(const float* p) {
    if constexpr (is_scalar<Float>) {
        return *p;
    } else if constexpr (lanes<Float> == 16) {
        return Float(_mm512_zextps256_ps512(_mm256_load_ps(p)));
    } else {
        return Float::load_aligned(p);
    }
}

/// min/max as the native instructions (minps/maxps: either operand if one is NaN). Only where
/// widths need not agree bit for bit on NaN, such as the conservative box test.
template <class Float>
[[nodiscard]] inline Float fast_min(const Float& a, const Float& b) {
    if constexpr (is_scalar<Float>) return a < b ? a : b; else return xsimd::min(a, b);
}
template <class Float>
[[nodiscard]] inline Float fast_max(const Float& a, const Float& b) {
    if constexpr (is_scalar<Float>) return a > b ? a : b; else return xsimd::max(a, b);
}

/// out[n] = the largest lane of v[n], for 16 values at once; no lane of any v[n] may be NaN.
/// SIMD: one reduction tree for all 16, each step combining two registers into one that holds
/// half of each (a transpose with maxps), instead of one tree per value: an 8-lane value costs
/// 3 steps of 3 instructions for 8 values rather than 7 instructions for each (AVX2: 21 against
/// 56; AVX-512: 45 against about 130 for 16). Lane i meets lane i + w/2, then i + w/4, ..., as
/// in a single reduction, so the largest lane is found whatever the order (on equal values,
/// such as -0 and +0, either may come out). `out` is 64-byte aligned.
template <class Float>
inline void lane_max_16(const Float* v, float* out) {
    if constexpr (is_scalar<Float>) {
        for (int n = 0; n < 16; ++n) out[n] = v[n];
    } else if constexpr (lanes<Float> == 16) {
        __m512 s[8], t[4], u[2];
        for (int p = 0; p < 8; ++p) {  // lane i against i + 8: v[2p] in lanes 0-7, v[2p+1] in 8-15
            const __m512 a = v[2 * p], b = v[2 * p + 1];
            s[p] = _mm512_max_ps(_mm512_shuffle_f32x4(a, b, _MM_SHUFFLE(3, 2, 3, 2)),
                                 _mm512_shuffle_f32x4(a, b, _MM_SHUFFLE(1, 0, 1, 0)));
        }
        for (int q = 0; q < 4; ++q)  // i against i + 4: v[4q + k] in 128-bit chunk k
            t[q] = _mm512_max_ps(_mm512_shuffle_f32x4(s[2 * q], s[2 * q + 1], _MM_SHUFFLE(3, 1, 3, 1)),
                                 _mm512_shuffle_f32x4(s[2 * q], s[2 * q + 1], _MM_SHUFFLE(2, 0, 2, 0)));
        for (int r = 0; r < 2; ++r) {  // i against i + 2: chunk k holds v[8r + k] in 0-1, v[8r + 4 + k] in 2-3
            const __m512d a = _mm512_castps_pd(t[2 * r]), b = _mm512_castps_pd(t[2 * r + 1]);
            u[r] = _mm512_max_ps(_mm512_castpd_ps(_mm512_unpackhi_pd(a, b)), _mm512_castpd_ps(_mm512_unpacklo_pd(a, b)));
        }
        // i against i + 1: lane 4k + j holds v[k + 4j]; the permutation puts v[n] in lane n.
        const __m512 w = _mm512_max_ps(_mm512_shuffle_ps(u[0], u[1], 0xDD), _mm512_shuffle_ps(u[0], u[1], 0x88));
        const __m512i order = _mm512_setr_epi32(0, 4, 8, 12, 1, 5, 9, 13, 2, 6, 10, 14, 3, 7, 11, 15);
        _mm512_store_ps(out, _mm512_permutexvar_ps(order, w));
    } else if constexpr (lanes<Float> == 8) {
        for (int half = 0; half < 2; ++half) {
            const Float* x = v + 8 * half;
            __m256 s[4], t[2];
            for (int p = 0; p < 4; ++p) {  // lane i against i + 4: x[2p] in lanes 0-3, x[2p+1] in 4-7
                const __m256 a = x[2 * p], b = x[2 * p + 1];
                s[p] = _mm256_max_ps(_mm256_permute2f128_ps(a, b, 0x31), _mm256_permute2f128_ps(a, b, 0x20));
            }
            for (int q = 0; q < 2; ++q) {  // i against i + 2: half h holds x[4q + h] in 0-1, x[4q + 2 + h] in 2-3
                const __m256d a = _mm256_castps_pd(s[2 * q]), b = _mm256_castps_pd(s[2 * q + 1]);
                t[q] = _mm256_max_ps(_mm256_castpd_ps(_mm256_unpackhi_pd(a, b)),
                                     _mm256_castpd_ps(_mm256_unpacklo_pd(a, b)));
            }
            // i against i + 1: lane 4h + j holds x[h + 2j].
            const __m256 w = _mm256_max_ps(_mm256_shuffle_ps(t[0], t[1], 0xDD), _mm256_shuffle_ps(t[0], t[1], 0x88));
            const __m256i order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
            _mm256_store_ps(out + 8 * half, _mm256_permutevar8x32_ps(w, order));
        }
    } else {
        static_assert(lanes<Float> == 4);
        for (int g = 0; g < 4; ++g) {
            const Float* x = v + 4 * g;
            __m128 s[2];
            for (int p = 0; p < 2; ++p) {  // lane i against i + 2: x[2p] in lanes 0-1, x[2p+1] in 2-3
                const __m128 a = x[2 * p], b = x[2 * p + 1];
                s[p] = _mm_max_ps(_mm_movehl_ps(b, a), _mm_movelh_ps(a, b));
            }
            // i against i + 1: lane j holds x[j].
            _mm_store_ps(out + 4 * g, _mm_max_ps(_mm_shuffle_ps(s[0], s[1], 0xDD), _mm_shuffle_ps(s[0], s[1], 0x88)));
        }
    }
}

/// The mask whose lane i is bit i of `bits` (the inverse of `bitmask`).
template <class Float>
[[nodiscard]] inline Mask<Float> from_bitmask(std::uint32_t bits) {
    if constexpr (is_scalar<Float>) {
        return (bits & 1u) != 0;
    } else if constexpr (lanes<Float> == 16) {
        return Mask<Float>(__mmask16(bits));
    } else {
        alignas(64) std::int32_t bit[lanes<Float>];
        for (int i = 0; i < lanes<Float>; ++i) bit[i] = 1 << i;
        return float_mask<Float>((Int<Float>(std::int32_t(bits)) & Int<Float>::load_aligned(bit)) != Int<Float>(0));
    }
}

/// Lanes where `x` is +0, -0 or NaN (the compare predicate EQ_UQ): one compare on AVX and
/// AVX-512; SSE4.2's compares have no such predicate, so there it is == 0 or unordered.
[[nodiscard]] inline bool zero_or_nan(float x) { return x == 0.f || x != x; }
template <class A>
[[nodiscard]] inline xsimd::batch_bool<float, A> zero_or_nan(const xsimd::batch<float, A>& x) {
    if constexpr (std::is_base_of_v<xsimd::avx512f, A>) {
        return xsimd::batch_bool<float, A>(_mm512_cmp_ps_mask(x, _mm512_setzero_ps(), _CMP_EQ_UQ));
    } else if constexpr (std::is_base_of_v<xsimd::avx, A>) {
        return xsimd::batch_bool<float, A>(_mm256_cmp_ps(x, _mm256_setzero_ps(), _CMP_EQ_UQ));
    } else {
        return xsimd::batch_bool<float, A>(_mm_or_ps(_mm_cmpeq_ps(x, _mm_setzero_ps()), _mm_cmpunord_ps(x, x)));
    }
}

/// Number of set lanes.
template <class M>
[[nodiscard]] inline int popcount(const M& m) { return __builtin_popcount(bitmask(m)); }

RT_ISA_END
}  // namespace rt::simd

namespace rt::simd {
RT_ISA_BEGIN

/// base[idx] per lane. xsimd 8.1's gather is scalar inserts anyway; the lane loop says so.
/// Used for material and primitive fields in shading, never in the intersection loops.
/// RT_INLINE: left to GCC, whether shade() inlines it depends on what else its translation unit
/// holds (docs/benchmarks.md, "Wavefront, session 6").
template <class Float>
[[nodiscard]] RT_INLINE Float gather(const float* base, const Int<Float>& idx) {
    if constexpr (is_scalar<Float>) {
        return base[idx];
    } else {
        constexpr int w = lanes<Float>;
        alignas(64) std::int32_t i[w];
        alignas(64) float v[w];
        idx.store_aligned(i);
        for (int k = 0; k < w; ++k) v[k] = base[i[k]];
        return Float::load_aligned(v);
    }
}
template <class Float>
[[nodiscard]] RT_INLINE Int<Float> gather(const std::int32_t* base, const Int<Float>& idx) {
    if constexpr (is_scalar<Float>) {
        return base[idx];
    } else {
        constexpr int w = lanes<Float>;
        alignas(64) std::int32_t i[w];
        idx.store_aligned(i);
        for (int k = 0; k < w; ++k) i[k] = base[i[k]];
        return Int<Float>::load_aligned(i);
    }
}

/// base[idx] per lane: the hardware gather where the ISA has one (AVX2, AVX-512: one instruction
/// per packet), else gather's lane loop. For reading queued rays through a permutation
/// (render/queue.h) and a ray stream's rays by id (bvh/stream.h).
template <class Float, class T>
[[nodiscard]] RT_INLINE auto gather_lanes(const T* base, const Int<Float>& idx) {
    static_assert(sizeof(T) == 4);
    if constexpr (is_scalar<Float>) {
        return base[idx];
    } else {
        using Arch = typename Float::arch_type;
        if constexpr (std::is_base_of_v<xsimd::avx512f, Arch>) {
            if constexpr (std::is_same_v<T, float>) return Float(_mm512_i32gather_ps(idx, base, 4));
            else return Int<Float>(_mm512_i32gather_epi32(idx, base, 4));
        } else if constexpr (std::is_base_of_v<xsimd::avx2, Arch>) {
            if constexpr (std::is_same_v<T, float>) return Float(_mm256_i32gather_ps(base, idx, 4));
            else return Int<Float>(_mm256_i32gather_epi32(reinterpret_cast<const int*>(base), idx, 4));
        } else {
            return gather<Float>(base, idx);
        }
    }
}

/// out[i] = int64(double(x[i]) * 2^32 + 0.5), the fixed point of render/film.h's `to_fixed`, for
/// every lane, where 0 <= x[i] <= 2^30 (the caller clamps; other inputs are outside the
/// contract). `out` holds lanes<Float> values, 64-byte aligned. Every form is that expression's
/// exact value, floor(x * 2^32 + 1/2): x * 2^32 has at most 24 significant bits and is exact in
/// double, and the rounded sum truncates to the real sum's floor (docs/benchmarks.md, "Film
/// deposit, session 9, round 2"). AVX-512 (DQ): both halves to double, scale, + 0.5 and
/// vcvttpd2qq. AVX2 has no double-to-int64 conversion: x = floor(x) + frac, the integer part by
/// vcvttps2dq shifted up 32 bits, the fraction's floor(frac * 2^32 + 1/2) < 2^32 + 1 in double
/// made an integer by the 2^52 bias. SSE4.2 and width 1: the scalar expression lane by lane.
template <class Float>
RT_INLINE void store_fixed32(std::int64_t* out, const Float& x) {
    if constexpr (is_scalar<Float>) {
        *out = std::int64_t(double(x) * 4294967296.0 + 0.5);
    } else {
        using Arch = typename Float::arch_type;
        if constexpr (std::is_base_of_v<xsimd::avx512f, Arch>) {
            const __m512 v = x;
            const __m512d scale = _mm512_set1_pd(4294967296.0), half = _mm512_set1_pd(0.5);
            const __m512d lo = _mm512_cvtps_pd(_mm512_castps512_ps256(v));
            const __m512d hi = _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(v), 1)));
            _mm512_store_si512(out, _mm512_cvttpd_epi64(_mm512_add_pd(_mm512_mul_pd(lo, scale), half)));
            _mm512_store_si512(out + 8, _mm512_cvttpd_epi64(_mm512_add_pd(_mm512_mul_pd(hi, scale), half)));
        } else if constexpr (std::is_base_of_v<xsimd::avx2, Arch>) {
            const __m256 v = x;
            const __m256 whole = _mm256_floor_ps(v);        // exact, <= 2^30
            const __m256 frac = _mm256_sub_ps(v, whole);    // exact, in [0, 1)
            const __m256i top = _mm256_cvttps_epi32(whole); // fits: <= 2^30
            const __m256d scale = _mm256_set1_pd(4294967296.0), half = _mm256_set1_pd(0.5);
            const __m256d bias = _mm256_set1_pd(4503599627370496.0);  // 2^52
            const __m256i bias_bits = _mm256_castpd_si256(bias);
            const auto part = [&](__m128 f, __m128i t) {
                const __m256d y = _mm256_floor_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_cvtps_pd(f), scale), half));
                const __m256i low = _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(y, bias)), bias_bits);
                return _mm256_add_epi64(_mm256_slli_epi64(_mm256_cvtepu32_epi64(t), 32), low);
            };
            _mm256_store_si256(reinterpret_cast<__m256i*>(out),
                               part(_mm256_castps256_ps128(frac), _mm256_castsi256_si128(top)));
            _mm256_store_si256(reinterpret_cast<__m256i*>(out + 4),
                               part(_mm256_extractf128_ps(frac, 1), _mm256_extracti128_si256(top, 1)));
        } else {
            constexpr int w = lanes<Float>;
            alignas(64) float v[w];
            x.store_aligned(v);
            for (int k = 0; k < w; ++k) out[k] = std::int64_t(double(v[k]) * 4294967296.0 + 0.5);
        }
    }
}

/// Calls f(lane) for every lane set in `m`, lowest first (scatters to scalar sinks).
template <class M, class F>
RT_INLINE void for_each_lane(const M& m, F&& f) {
    for (std::uint32_t bits = bitmask(m); bits != 0; bits &= bits - 1) f(__builtin_ctz(bits));
}

RT_ISA_END
}  // namespace rt::simd
