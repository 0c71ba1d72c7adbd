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

/// max - min of `x` over the lanes of `active`.
template <class Float>
[[nodiscard]] inline float lane_spread(const Float& x, const simd::Mask<Float>& active) {
    constexpr float inf = std::numeric_limits<float>::infinity();
    alignas(64) float lo[simd::lanes<Float>], hi[simd::lanes<Float>];
    simd::store<Float>(lo, simd::select(active, x, Float(inf)));
    simd::store<Float>(hi, simd::select(active, x, Float(-inf)));
    float min = inf, max = -inf;
    for (int k = 0; k < simd::lanes<Float>; ++k) min = std::min(min, lo[k]), max = std::max(max, hi[k]);
    return max - min;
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
    const float dirs = lane_spread(ray.dir.x, active) + lane_spread(ray.dir.y, active) + lane_spread(ray.dir.z, active);
    if (!(dirs > incoherent_direction_spread)) return PacketPlan::mixed;
    const float orgs = lane_spread(ray.org.x, active) + lane_spread(ray.org.y, active) + lane_spread(ray.org.z, active);
    return orgs > incoherent_origin_spread * bvh.extent ? PacketPlan::single : PacketPlan::mixed;
}

RT_ISA_END
}  // namespace rt
