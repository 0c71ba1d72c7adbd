// Packet planning: whether a packet walks the tree together or one ray at a time.
#pragma once

#include <algorithm>
#include <cstddef>
#include <limits>

#include "bvh/wide.h"
#include "core/ray.h"

namespace rt {
RT_ISA_BEGIN

/// SIMD: how a packet is traversed: together with each slab's planes shared by all lanes (every lane's
/// direction has the same signs), together with per-lane planes (signs differ, but the rays are
/// near each other: reflections of neighbouring pixels), or one ray at a time (incoherent: both
/// directions and origins spread across the scene, where packet traversal is slower than single
/// rays, while for the renderer's divergent packets it is faster: docs/design-notes.md).
enum class PacketPlan { ordered, mixed, single };

/// Incoherent: direction components spanning more than this (summed over the axes), and
/// origins spanning more than this fraction of the scene box (summed over the axes).
inline constexpr float incoherent_direction_spread = 1.0f;
inline constexpr float incoherent_origin_spread = 0.25f;

/// An ordered packet keeps its bounds (bvh/node_test.h, packet_children) through the whole walk
/// when the tree has at least this many 8-wide nodes, and walks without them otherwise: a deep
/// tree's every level culls children, a tree of a few nodes pays the bounds for nothing
/// (docs/benchmarks.md, "BVH traversal, session 7, round 2").
inline constexpr std::size_t packet_bounds_min_nodes = 64;

/// max - min over the lanes of `active` of each of six values `x`, NaN lanes left out (-inf
/// where no lane is left). SIMD: the twelve reductions (a minimum as minus the maximum of the
/// negated lanes) share one lane_max_16 tree (docs/benchmarks.md, "spheres_2000, session 10").
template <class Float>
inline void lane_spreads(const Float* const (&x)[6], const simd::Mask<Float>& active, float (&spread)[6]) {
    const Float none(-std::numeric_limits<float>::infinity());
    Float rows[16];
    for (int i = 0; i < 6; ++i) {
        const simd::Mask<Float> taken = active && *x[i] == *x[i];
        rows[i] = simd::select(taken, *x[i], none);
        rows[6 + i] = simd::select(taken, -*x[i], none);
    }
    rows[12] = rows[13] = rows[14] = rows[15] = none;
    alignas(64) float m[16];
    simd::lane_max_16<Float>(rows, m);
    for (int i = 0; i < 6; ++i) {
        const float min = -m[6 + i];
        spread[i] = m[i] - min;
    }
}

/// The plan for the lanes of `active`; near_row gets each axis's near plane row (0 or 8) for
/// the ordered plan.
template <class Float>
[[nodiscard]] inline PacketPlan plan_packet(const WideBvh& bvh, const Ray<Float>& ray, const Vec3<Float>& inv,
                                            const simd::Mask<Float>& active, int near_row[3]) {
    const std::uint32_t live = simd::bitmask(active);
    const std::uint32_t neg[3] = {simd::bitmask(inv.x < Float(0.f)) & live, simd::bitmask(inv.y < Float(0.f)) & live,
                                  simd::bitmask(inv.z < Float(0.f)) & live};
    bool common = true;
    for (int a = 0; a < 3; ++a) {
        common = common && (neg[a] == 0 || neg[a] == live);
        near_row[a] = neg[a] != 0 ? wide_arity : 0;
    }
    if (common) return PacketPlan::ordered;
    float spread[6];
    lane_spreads<Float>({&ray.dir.x, &ray.dir.y, &ray.dir.z, &ray.org.x, &ray.org.y, &ray.org.z}, active, spread);
    const float dirs = spread[0] + spread[1] + spread[2];
    if (!(dirs > incoherent_direction_spread)) return PacketPlan::mixed;
    const float orgs = spread[3] + spread[4] + spread[5];
    return orgs > incoherent_origin_spread * bvh.extent ? PacketPlan::single : PacketPlan::mixed;
}

RT_ISA_END
}  // namespace rt
