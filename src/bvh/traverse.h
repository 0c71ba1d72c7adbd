// The BVH queries: closest hit and any hit through the 8-wide BVH (bvh/wide.h), one ray or a packet.
// Both queries are one body with a compile-time flag.
//
// SIMD: one ray: the 8 child boxes of a node are tested together, one child per lane (one slab
// test, bvh/node_test.h), the children hit are visited nearest first, and a leaf's groups are
// tested one primitive per lane (Wald, Benthin, Boulos 2008; Embree's BVH8).
// SIMD: a packet (W rays, one per lane) is planned first (bvh/packet_plan.h): rays whose directions
// share an octant test each child box against all W rays with the planes they share, rays whose
// signs differ but that stay near each other (reflections of neighbouring pixels) do the same with
// per-lane planes, and a subtree no live lane reaches is skipped (Wald, Slusallek, Benthin 2001);
// only incoherent packets (directions and origins both spread) are traced one ray at a time.
// The loops are in bvh/walk.h, the leaf tests in bvh/leaf.h.
// Slab tests are made conservative as in Ize 2013, "Robust BVH ray traversal"; with boxes padded
// by the build, any primitive hit is reached, so every traversal order finds the same hit.
#pragma once

#include "bvh/leaf.h"
#include "bvh/packet_plan.h"
#include "bvh/walk.h"

namespace rt {
RT_ISA_BEGIN

/// The walk of query_one, its ray prepared for node tests (`node_ray`) and for the kinds'
/// group tests (`rays`, each kind's part made when a leaf first needs it) in the caller's frame.
/// Not inlined, and both read through references that a store to (t, id) might alias: the
/// compiler then loads each value where a test needs it, instead of copying the prepared rays
/// into registers held across the whole walk, which spilled and restored a dozen values around
/// every leaf visited (docs/benchmarks.md, "BVH traversal, session 5").
template <class Float, bool any_hit, class Counters>
[[gnu::noinline]] bool walk_one(const WideBvh& bvh, const NodeLanes<Float>& node_ray, const Ray<float>& ray, OneRays& rays,
                                float& t, std::int32_t& id) {
    const auto far = [&]() RT_INLINE_LAMBDA { return t; };
    bool blocked = false;
    traverse_single<Float, Counters>(bvh, node_ray, far, [&](const LeafGroups& leaf) RT_INLINE_LAMBDA {
        blocked = one_ray_leaf<Float, any_hit, Counters>(bvh, leaf, ray, rays, t, id);
        return blocked;
    });
    return blocked;
}

/// One ray through the tree, children and primitives in lanes of `Float`. Closest hit
/// (`any_hit` false): (t, id) updated in place, `t` starting at the segment's far end; returns
/// false. Any hit: returns true if something blocks (t_min, t).
/// `node` is `ray` prepared for node tests (prepare_node_ray, or node_ray_of with the ray's
/// reciprocal direction where a caller has it).
template <class Float, bool any_hit, class Counters = NoCounters>
RT_INLINE bool query_one(const WideBvh& bvh, const Ray<float>& ray, const NodeRay& node, float& t, std::int32_t& id) {
    const NodeLanes<Float> node_ray = node_lanes<Float>(node);
    OneRays rays = one_rays(PrimitiveKinds{});
    return walk_one<Float, any_hit, Counters>(bvh, node_ray, ray, rays, t, id);
}
template <class Float, bool any_hit, class Counters = NoCounters>
RT_INLINE bool query_one(const WideBvh& bvh, const Ray<float>& ray, float& t, std::int32_t& id) {
    return query_one<Float, any_hit, Counters>(bvh, ray, prepare_node_ray(ray), t, id);
}

/// The query of the lanes of `active` (closest hit: `hit` updated; any hit: returns the lanes
/// blocked within (t_min, hit.t)). At width 1, `Counters` count the nodes and primitive tests
/// of the one-ray walk; wider traversal counts nothing (its work per ray depends on the packet:
/// see render/aov.h).
template <class Float, bool any_hit, class Counters = NoCounters>
RT_INLINE simd::Mask<Float> bvh_query(const WideBvh& bvh, const Ray<Float>& ray, Hit<Float>& hit,
                                      simd::Mask<Float> active) {
    if constexpr (simd::is_scalar<Float>) {
        return query_one<float, any_hit, Counters>(bvh, ray, hit.t, hit.prim);
    } else {
        constexpr int w = simd::lanes<Float>;
        const Vec3<Float> inv = safe_inverse(ray.dir);
        int near_row[3] = {0, 0, 0};
        const PacketPlan plan = plan_packet(bvh, ray, inv, active, near_row);
        if (plan == PacketPlan::single) {
            // SIMD: incoherent: one ray at a time, each testing 8 children or primitives per step.
            // Each lane's reciprocal direction is the packet's `inv` (safe_inverse lane by lane: the
            // same division and selects as the scalar one), not three divisions again per ray
            // (docs/benchmarks.md, "Embree rows, session 10").
            alignas(64) float ox[w], oy[w], oz[w], dx[w], dy[w], dz[w], ix[w], iy[w], iz[w], t_min[w], t[w];
            alignas(64) std::int32_t id[w];
            simd::store<Float>(ox, ray.org.x), simd::store<Float>(oy, ray.org.y), simd::store<Float>(oz, ray.org.z);
            simd::store<Float>(dx, ray.dir.x), simd::store<Float>(dy, ray.dir.y), simd::store<Float>(dz, ray.dir.z);
            simd::store<Float>(ix, inv.x), simd::store<Float>(iy, inv.y), simd::store<Float>(iz, inv.z);
            simd::store<Float>(t_min, ray.t_min);
            simd::store<Float>(t, hit.t);
            if constexpr (!any_hit) simd::store<Float>(id, hit.prim);
            std::uint32_t found = 0;
            simd::for_each_lane(active, [&](int k) {
                Ray<float> r;
                r.org = {ox[k], oy[k], oz[k]};
                r.dir = {dx[k], dy[k], dz[k]};
                r.t_min = t_min[k];
                const NodeRay node = node_ray_of(r.org, {ix[k], iy[k], iz[k]}, r.t_min);
                if (query_one<Float, any_hit>(bvh, r, node, t[k], id[k])) found |= 1u << k;
            });
            if constexpr (!any_hit) {
                hit.t = simd::load<Float>(t);
                hit.prim = simd::load<Float>(id);
            }
            return simd::from_bitmask<Float>(found);
        }
        simd::Mask<Float> blocked(false);
        const auto rays = packet_rays(ray, PrimitiveKinds{});  // once per packet, not per primitive
        PacketLanes<Float> lanes(ray);  // its lanes as single rays, for leaves few lanes reach
        // An ordered packet over a tree of at least packet_bounds_min_nodes nodes culls each
        // node's children against its bounds first (bvh/node_test.h); the other packets run
        // the loop without that code.
        PacketBounds bounds;
        const auto bound = [&]() RT_INLINE_LAMBDA -> const PacketBounds* {
            return bound_packet(ray, inv, active, near_row, bounds) ? &bounds : nullptr;
        };
        const auto live = [&]() RT_INLINE_LAMBDA {
            if constexpr (any_hit) return active && !blocked;
            else return active;
        };
        const auto far = [&]() RT_INLINE_LAMBDA { return hit.t; };
        const auto leaf = [&](const LeafGroups& groups, const PacketBounds* cull, float cull_far,
                              const simd::Mask<Float>& reach) RT_INLINE_LAMBDA {
            packet_leaf<Float, any_hit>(bvh, groups, rays, lanes, hit, blocked, cull, cull_far, reach);
        };
        if (plan == PacketPlan::mixed) traverse_packet<Float, false>(bvh, ray, inv, false, near_row, bound, live, far, leaf);
        else if (bvh.nodes.size() >= packet_bounds_min_nodes)
            traverse_packet<Float, true>(bvh, ray, inv, true, near_row, bound, live, far, leaf);
        else traverse_packet<Float, false>(bvh, ray, inv, true, near_row, bound, live, far, leaf);
        return blocked;
    }
}

/// Closest hit through the BVH; the same hit (primitive and t bits) as testing every primitive.
template <class Float, class Counters = NoCounters>
[[nodiscard]] inline Hit<Float> bvh_closest(const WideBvh& bvh, const Ray<Float>& ray, simd::Mask<Float> active) {
    Hit<Float> hit;
    if (bvh.nodes.empty() || simd::none(active)) return hit;
    (void)bvh_query<Float, false, Counters>(bvh, ray, hit, active);
    return hit;
}

/// Lanes of `active` whose segment (t_min, t_max) is blocked by some primitive.
template <class Float, class Counters = NoCounters>
[[nodiscard]] inline simd::Mask<Float> bvh_occluded(const WideBvh& bvh, const Ray<Float>& ray, const Float& t_max,
                                                    simd::Mask<Float> active) {
    if (bvh.nodes.empty() || simd::none(active)) return simd::Mask<Float>(false);
    Hit<Float> segment;
    segment.t = t_max;
    return bvh_query<Float, true, Counters>(bvh, ray, segment, active);
}

RT_ISA_END
}  // namespace rt
