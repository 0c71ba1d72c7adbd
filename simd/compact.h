// Stream compaction: store the lanes of a packet selected by a mask contiguously (left-packing).
// AVX-512 has it in hardware (vcompressps); AVX2 and SSE permute with a lookup table; width 1 is a branch-free store.
#pragma once

#include <immintrin.h>

#include <array>
#include <cstdint>
#include <type_traits>

#include "simd/lanes.h"

namespace rt::simd {
RT_ISA_BEGIN

namespace detail {
/// For each 8-bit mask, the indices of its set lanes packed as nibbles, lowest lane first.
inline constexpr std::array<std::uint32_t, 256> compact_table_8 = [] {
    std::array<std::uint32_t, 256> t{};
    for (unsigned m = 0; m < 256; ++m) {
        std::uint32_t packed = 0;
        int k = 0;
        for (unsigned lane = 0; lane < 8; ++lane)
            if (m & (1u << lane)) packed |= lane << (4 * k++);
        t[m] = packed;
    }
    return t;
}();

/// For each 4-bit mask, a pshufb control moving the set 32-bit lanes to the front.
inline constexpr std::array<std::array<std::uint8_t, 16>, 16> compact_table_4 = [] {
    std::array<std::array<std::uint8_t, 16>, 16> t{};
    for (unsigned m = 0; m < 16; ++m) {
        int k = 0;
        for (unsigned lane = 0; lane < 4; ++lane) {
            if (!(m & (1u << lane))) continue;
            for (unsigned b = 0; b < 4; ++b) t[m][std::size_t(4 * k) + b] = std::uint8_t(4 * lane + b);
            ++k;
        }
        for (; k < 4; ++k)
            for (unsigned b = 0; b < 4; ++b) t[m][std::size_t(4 * k) + b] = 0x80;
    }
    return t;
}();
}  // namespace detail

/// Writes the lanes of `v` selected by `keep` to dst[0], dst[1], ... in lane order and returns
/// how many. May write up to lanes<Float> elements (dst needs one packet of slack).
template <class Float, class T, class V>
inline int compress_store(T* dst, const V& v, const Mask<Float>& keep) {
    static_assert(sizeof(T) == 4);
    if constexpr (is_scalar<Float>) {
        *dst = v;  // SIMD: branch-free at width 1: always store, advance only when kept
        return keep ? 1 : 0;
    } else {
        using Arch = typename Float::arch_type;
        const std::uint32_t bits = bitmask(keep);
        const int count = __builtin_popcount(bits);
        if constexpr (std::is_base_of_v<xsimd::avx512f, Arch>) {
            const __mmask16 k = __mmask16(bits);
            if constexpr (std::is_same_v<T, float>) {
                _mm512_mask_compressstoreu_ps(dst, k, v);
            } else {
                _mm512_mask_compressstoreu_epi32(dst, k, v);
            }
        } else if constexpr (std::is_base_of_v<xsimd::avx2, Arch>) {
            const __m256i shifts = _mm256_setr_epi32(0, 4, 8, 12, 16, 20, 24, 28);
            const __m256i idx = _mm256_and_si256(
                _mm256_srlv_epi32(_mm256_set1_epi32(int(detail::compact_table_8[bits])), shifts), _mm256_set1_epi32(7));
            if constexpr (std::is_same_v<T, float>) {
                _mm256_storeu_ps(dst, _mm256_permutevar8x32_ps(v, idx));
            } else {
                _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst), _mm256_permutevar8x32_epi32(v, idx));
            }
        } else {
            const __m128i ctl = _mm_loadu_si128(reinterpret_cast<const __m128i*>(detail::compact_table_4[bits].data()));
            if constexpr (std::is_same_v<T, float>) {
                _mm_storeu_ps(dst, _mm_castsi128_ps(_mm_shuffle_epi8(_mm_castps_si128(v), ctl)));
            } else {
                _mm_storeu_si128(reinterpret_cast<__m128i*>(dst), _mm_shuffle_epi8(v, ctl));
            }
        }
        return count;
    }
}

RT_ISA_END
}  // namespace rt::simd
