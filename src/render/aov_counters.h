// Counters that fill an AovTile as rays are traced: the `Counters` of the traversal and the renderers
// when AOVs are asked for (NoCounters, in bvh/traverse.h, everywhere else).
#pragma once

#include "render/aov.h"
#include "simd/lanes.h"

namespace rt {
RT_ISA_BEGIN

/// Per-pixel counts of the rays a tile traces. trace() and shadow() name the pixel of each live
/// lane; node() and tests() charge the pixel named last, which is exact at width 1 (one ray
/// at a time), where the deterministic AOV pass runs; wider traversal does not call them.
class PixelCounters {
public:
    static constexpr bool enabled = true;
    explicit PixelCounters(AovTile& tile) : tile_(tile) {}

    /// A closest-hit query of the rays in `active` at bounce `depth`.
    template <class Float>
    void trace(const simd::Int<Float>& pixel, const simd::Mask<Float>& active, int depth) {
        const double share = double(simd::popcount(active)) / double(simd::lanes<Float>);
        alignas(64) std::int32_t p[simd::lanes<Float>];
        simd::store<Float>(p, pixel);
        simd::for_each_lane(active, [&](int k) {
            const std::size_t i = std::size_t(p[k]);
            tile_.lane_share[i] += share;
            ++tile_.lane_rays[i];
            ++tile_.rays[i];
            tile_.depth[i] = std::max(tile_.depth[i], depth);
            current_ = i;
        });
    }
    /// An any-hit query of the shadow rays in `active`.
    template <class Float>
    void shadow(const simd::Int<Float>& pixel, const simd::Mask<Float>& active) {
        alignas(64) std::int32_t p[simd::lanes<Float>];
        simd::store<Float>(p, pixel);
        simd::for_each_lane(active, [&](int k) {
            current_ = std::size_t(p[k]);
            ++tile_.rays[current_];
        });
    }
    /// One BVH node's children tested.
    void node() { ++tile_.nodes[current_]; }
    /// `n` primitives tested.
    void tests(int n) { tile_.tests[current_] += std::uint64_t(n); }

private:
    AovTile& tile_;
    std::size_t current_ = 0;
};

RT_ISA_END
}  // namespace rt
