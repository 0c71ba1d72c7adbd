// Counters that fill an AovTile as rays are traced: the `Counters` of the traversal and the renderers
// when AOVs are asked for (NoCounters, in bvh/traverse.h, everywhere else).
#pragma once

#include <algorithm>

#include "render/aov.h"
#include "simd/lanes.h"

namespace rt {
RT_ISA_BEGIN

/// Per-pixel counts of the rays a tile traces, into the AovTile of this thread (`tile`, set by
/// render_tile_counted_at). Static, so that counters are a type, not an argument: the product's
/// functions keep their signatures. trace() and shadow() name the pixel of each live lane;
/// node() and tests() charge the pixel named last, which is exact at width 1 (one ray at a
/// time), where the deterministic AOV pass runs; wider traversal does not call them.
struct PixelCounters {
    static constexpr bool enabled = true;
    static inline thread_local AovTile* tile = nullptr;
    static inline thread_local std::size_t current = 0;

    /// A closest-hit query of the rays in `active` at bounce `depth`.
    template <class Float>
    static void trace(const simd::Int<Float>& pixel, const simd::Mask<Float>& active, int depth) {
        const double share = double(simd::popcount(active)) / double(simd::lanes<Float>);
        alignas(64) std::int32_t p[simd::lanes<Float>];
        simd::store<Float>(p, pixel);
        AovTile& t = *tile;
        simd::for_each_lane(active, [&](int k) {
            const std::size_t i = std::size_t(p[k]);
            t.lane_share[i] += share;
            ++t.lane_rays[i];
            ++t.rays[i];
            t.depth[i] = std::max(t.depth[i], depth);
            current = i;
        });
    }
    /// An any-hit query of the shadow rays in `active`.
    template <class Float>
    static void shadow(const simd::Int<Float>& pixel, const simd::Mask<Float>& active) {
        alignas(64) std::int32_t p[simd::lanes<Float>];
        simd::store<Float>(p, pixel);
        simd::for_each_lane(active, [&](int k) {
            current = std::size_t(p[k]);
            ++tile->rays[current];
        });
    }
    /// One BVH node's children tested.
    static void node() { ++tile->nodes[current]; }
    /// `n` primitives tested.
    static void tests(int n) { tile->tests[current] += std::uint64_t(n); }
};

RT_ISA_END
}  // namespace rt
