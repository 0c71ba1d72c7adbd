// Film: per-tile radiance sums in 64-bit fixed point, so the sum of a pixel's contributions is the
// same whatever order rays finish in (the wavefront, packet and scalar renderers all differ there).
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include "core/vec3.h"

namespace rt {

/// A tile of the image being accumulated. Each contribution (a weight times a colour, always
/// >= 0) is rounded once to a multiple of 2^-32 and added as an integer: integer addition is
/// associative, float addition is not. Values are clamped to [0, 2^30] per contribution, and a
/// pixel's sum saturates at INT64_MAX instead of overflowing (still the same in any order: every
/// term is >= 0, so the result is min(exact sum, INT64_MAX)).
struct FilmTile {
    int x0 = 0, y0 = 0, width = 0, height = 0;
    std::vector<std::int64_t> sum;  ///< 3 per pixel, row-major within the tile
    /// When set, pixel-samples started are added here as the tile is rendered (progress).
    std::atomic<std::uint64_t>* progress = nullptr;

    void reset(int x, int y, int w, int h) {
        x0 = x; y0 = y; width = w; height = h;
        sum.assign(std::size_t(3) * std::size_t(w) * std::size_t(h), 0);
    }
};

RT_ISA_BEGIN

/// One channel in fixed point: round(c * 2^32), NaN and negatives to 0, large values clamped.
[[nodiscard]] inline std::int64_t to_fixed(float c) {
    if (!(c > 0.f)) return 0;
    const double d = c < 1073741824.f ? double(c) : 1073741824.0;
    return std::int64_t(d * 4294967296.0 + 0.5);
}

/// A pixel channel's value on the image: its fixed-point sum over all samples, averaged.
[[nodiscard]] inline float film_value(std::int64_t sum, double inv_samples) {
    return float(double(sum) * (1.0 / 4294967296.0) * inv_samples);
}

/// sum += v for v >= 0, stopping at INT64_MAX.
inline void add_saturated(std::int64_t& sum, std::int64_t v) {
    if (__builtin_add_overflow(sum, v, &sum)) sum = INT64_MAX;
}

/// Adds `color` of each lane in `active` to that lane's pixel (an index into `film`).
/// SIMD: at AVX2 and AVX-512 the three channels are converted to fixed point on all lanes at once
/// (simd::store_fixed32: `to_fixed`'s bits for every float); the adds stay lane by lane in lane
/// order, since lanes of a packet can share a pixel. SSE4.2 and the scalar reference convert lane by
/// lane (docs/benchmarks.md, "Film deposit, session 9, round 2").
// SIMD: RT_INLINE: left to GCC, whether shade() inlines it depends on what else its translation unit
// holds (docs/benchmarks.md, "The kernel table without the probes").
template <class Float>
RT_INLINE void deposit(FilmTile& film, const simd::Int<Float>& pixel, const Vec3<Float>& color,
                       const simd::Mask<Float>& active) {
    if (simd::none(active)) return;
    constexpr int w = simd::lanes<Float>;
    alignas(64) std::int32_t p[w];
    simd::store<Float>(p, pixel);
    if constexpr (w >= 8) {
        // to_fixed's clamp: NaN, negatives and -0 to 0 (c > 0 is false), else min(c, 2^30).
        // SIMD: fast_min (vminps) gives 2^30 for a NaN, which the select then makes 0.
        const Float top(1073741824.f), zero(0.f);
        const auto clamp = [&](const Float& c) { return simd::select(c > zero, simd::fast_min(c, top), zero); };
        alignas(64) std::int64_t r[w], g[w], b[w];
        simd::store_fixed32<Float>(r, clamp(color.x));
        simd::store_fixed32<Float>(g, clamp(color.y));
        simd::store_fixed32<Float>(b, clamp(color.z));
        simd::for_each_lane(active, [&](int k) {
            std::int64_t* s = film.sum.data() + std::size_t(3) * std::size_t(p[k]);
            add_saturated(s[0], r[k]);
            add_saturated(s[1], g[k]);
            add_saturated(s[2], b[k]);
        });
    } else {
        alignas(64) float r[w], g[w], b[w];
        simd::store<Float>(r, color.x);
        simd::store<Float>(g, color.y);
        simd::store<Float>(b, color.z);
        simd::for_each_lane(active, [&](int k) {
            std::int64_t* s = film.sum.data() + std::size_t(3) * std::size_t(p[k]);
            add_saturated(s[0], to_fixed(r[k]));
            add_saturated(s[1], to_fixed(g[k]));
            add_saturated(s[2], to_fixed(b[k]));
        });
    }
}

RT_ISA_END
}  // namespace rt
