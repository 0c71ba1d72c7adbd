// Leaf intersectors: a leaf's groups of every kind against one ray or a packet, closest or any hit.
// The kinds come from the registration list (geometry/kinds.h) and their tests from their own
// files; nothing here names a kind.
#pragma once

#include <algorithm>
#include <new>
#include <tuple>
#include <utility>

#include "bvh/walk.h"
#include "geometry/all_kinds.h"
#include "geometry/group_boxes.h"

namespace rt {
RT_ISA_BEGIN

/// Per-lane (t, id) of a leaf group's candidates merged into (best_t, best_id) by the tie
/// rule (`beats`, core/ray.h). SIMD: lane by lane, only when some lane is a candidate.
template <class Float>
inline void merge_closest(const simd::Mask<Float>& candidates, const Float& t, const std::int32_t* ids,
                          float& best_t, std::int32_t& best_id) {
    if (simd::none(candidates)) return;
    alignas(64) float ts[simd::lanes<Float>];
    simd::store<Float>(ts, t);
    simd::for_each_lane(candidates, [&](int k) {
        if (beats<float>(ts[k], ids[k], best_t, best_id)) {
            best_t = ts[k];
            best_id = ids[k];
        }
    });
}

/// Lanes of a chunk that hold a primitive. SIMD: an AVX-512 register holds 8 in 16 lanes.
template <class Float>
[[nodiscard]] inline simd::Mask<Float> row_mask() {
    if constexpr (simd::lanes<Float> > wide_arity) return simd::first_lanes<Float>(wide_arity);
    else return simd::Mask<Float>(true);
}

/// The value of kind K in a PerKind.
template <class K, class T>
struct KindSlot {
    T value;
};

/// One value per kind, an aggregate of KindSlots, so that each value is built in place from
/// its kind's preparation (a std::tuple's constructor would copy it: a TriangleRay is
/// hundreds of bytes at AVX2, copied once per packet).
template <class... Slots>
struct PerKind : Slots... {};

/// The value of kind `K` in `values`.
template <class K, class T>
[[nodiscard]] RT_INLINE const T& slot(const KindSlot<K, T>& values) {
    return values.value;
}
template <class K, class T>
[[nodiscard]] RT_INLINE T& slot(KindSlot<K, T>& values) {
    return values.value;
}

/// One ray prepared for the group tests of kind K when a leaf first needs them: a query that
/// reaches no group of the kind never prepares (the triangle test's permutation and shear are
/// three divisions and a dozen selects), and the prepared values live in memory the leaf loop
/// writes, so the compiler does not hoist them (and the row offsets they give) out of the
/// traversal loop into spilled registers (docs/benchmarks.md, "BVH traversal, session 5").
template <class K>
class LazyOne {
public:
    [[nodiscard]] RT_INLINE const typename KindTests<K>::One& get(const Ray<float>& ray) {
        if (!ready_) {
            value_ = KindTests<K>::one(ray);
            ready_ = true;
        }
        return value_;
    }

private:
    typename KindTests<K>::One value_;  // set before its first read (ready_); not zeroed: a packet holds one per lane
    bool ready_ = false;
};

/// One ray's preparations for every kind, each made on first use (LazyOne).
template <class... K>
[[nodiscard]] RT_INLINE auto one_rays(KindList<K...>) {
    return PerKind<KindSlot<K, LazyOne<K>>...>{};
}
using OneRays = decltype(one_rays(PrimitiveKinds{}));

/// Rays in lanes prepared for the broadcast tests of every kind.
template <class Float, class... K>
[[nodiscard]] RT_INLINE auto packet_rays(const Ray<Float>& ray, KindList<K...>) {
    return PerKind<KindSlot<K, decltype(KindTests<K>::packet(ray))>...>{{KindTests<K>::packet(ray)}...};
}

/// One ray (its preparation `prepared` for kind K, t_min `t_min`) against group `g`, which holds
/// at least one primitive (SIMD: primitives in lanes). Closest hit (`any_hit` false): (t, id)
/// updated in place, `t` the segment's far end so far; returns false. Any hit: returns true if
/// something blocks (t_min, t). Counters::tests(n) counts the primitives tested (n per chunk of
/// the group).
template <class Float, bool any_hit, class Counters, class K>
RT_INLINE bool one_ray_group(const LeafGroup<K>& g, const typename KindTests<K>::One& prepared, float t_min, float& t,
                             std::int32_t& id) {
    constexpr int step = row_lanes<Float>;
    const simd::Mask<Float> live = row_mask<Float>();
    RT_ASSERT(g.count > 0);
    // Where one chunk holds the whole group (AVX2, AVX-512), the test does not read `count`: it
    // lies after the rows and ids (geometry/leaf_group.h), on a cache line that a group with no
    // candidate lane does not otherwise need (docs/benchmarks.md, "One-ray walk and memory,
    // session 9"). Padded lanes repeat the last primitive, so the full chunk gives the group's
    // answer.
    constexpr bool whole = step >= group_lanes && !counting<Counters>;
    bool blocked = false;
    for (int c = 0; (whole ? c == 0 : c < g.count) && !blocked; c += step) {
        if constexpr (counting<Counters>) Counters::tests(std::min(step, g.count - c));
        Float t_hit;
        const simd::Mask<Float> hits = KindTests<K>::template group<Float>(g, c, prepared, live, t_hit);
        const simd::Mask<Float> ahead = live && hits && t_hit > Float(t_min);
        if constexpr (any_hit) blocked = simd::any(ahead && t_hit < Float(t));
        else merge_closest<Float>(ahead && t_hit <= Float(t), t_hit, g.id + c, t, id);
    }
    return blocked;
}

/// One ray (`ray`, its preparations in `rays`) against the groups of a leaf (SIMD: primitives in
/// lanes), the last kind first. Closest hit (`any_hit` false): (t, id) updated in place, `t` the
/// segment's far end so far; returns false. Any hit: returns true if something blocks
/// (t_min, t). Counters::tests(n) counts the primitives tested (n per chunk of a group).
template <class Float, bool any_hit, class Counters = NoCounters>
RT_INLINE bool one_ray_leaf(const WideBvh& bvh, const LeafGroups& leaf, const Ray<float>& ray, OneRays& rays,
                            float& t, std::int32_t& id) {
    bool blocked = false;
    for_each_kind_reversed([&](auto kind) RT_INLINE_LAMBDA {
        using K = decltype(kind);
        const std::int32_t gi = leaf[kind_ordinal<K>];
        if (gi == 0 || blocked) return;
        const LeafGroup<K>& g = bvh.groups_of<K>()[std::size_t(gi)];
        blocked = one_ray_group<Float, any_hit, Counters>(g, slot<K>(rays).get(ray), ray.t_min, t, id);
    });
    return blocked;
}

/// SIMD: the lanes of a packet as single rays, for the leaf groups that few of its lanes reach
/// (packet_leaf): each such lane tests the group's primitives in lanes, 8 per instruction,
/// instead of each primitive being broadcast to every lane (the switch from packets to single
/// rays of Benthin, Wald, Woop, Ernst, Mark 2012, "Combining single and packet-ray tracing for
/// arbitrary ray distributions on the Intel MIC architecture", in Embree's hybrid traversal).
/// The lanes are stored, and each lane's preparation made, when a leaf first needs them.
template <class Float>
class PacketLanes {
public:
    static constexpr int width = simd::lanes<Float>;
    explicit PacketLanes(const Ray<Float>& ray) : packet_(ray) {}

    /// Lane k of the packet as one ray.
    [[nodiscard]] RT_INLINE Ray<float> ray(int k) {
        if (!stored_) {
            simd::store<Float>(ox_, packet_.org.x), simd::store<Float>(oy_, packet_.org.y);
            simd::store<Float>(oz_, packet_.org.z), simd::store<Float>(dx_, packet_.dir.x);
            simd::store<Float>(dy_, packet_.dir.y), simd::store<Float>(dz_, packet_.dir.z);
            simd::store<Float>(t_min_, packet_.t_min);
            for (int i = 0; i < width; ++i) new (&rays_[i]) OneRays(one_rays(PrimitiveKinds{}));
            stored_ = true;
        }
        Ray<float> r;
        r.org = {ox_[k], oy_[k], oz_[k]};
        r.dir = {dx_[k], dy_[k], dz_[k]};
        r.t_min = t_min_[k];
        return r;
    }
    /// Lane k's preparation for kind K (after ray(k)).
    template <class K>
    [[nodiscard]] RT_INLINE const typename KindTests<K>::One& prepared(int k, const Ray<float>& r) {
        return slot<K>(rays_[k]).get(r);
    }

private:
    const Ray<Float>& packet_;
    bool stored_ = false;
    alignas(64) float ox_[width], oy_[width], oz_[width], dx_[width], dy_[width], dz_[width], t_min_[width];
    union {  // constructed with the lanes (ray): a packet that never needs them never builds them
        OneRays rays_[width];
    };
};

/// A group is tested lane by lane (PacketLanes) when twice its `lanes` live lanes times its
/// chunks (row_lanes primitives each) are at most its primitives: a lane's group test costs
/// about what a broadcast test of one primitive does, plus the lane's extraction and merge
/// (docs/benchmarks.md, "BVH traversal, session 7").
inline constexpr int by_lanes_factor = 2;
template <class Float>
[[nodiscard]] RT_INLINE bool by_lanes(int count, int lanes) {
    constexpr int step = row_lanes<Float>;
    return by_lanes_factor * lanes * ((count + step - 1) / step) <= count;
}

/// The lanes `todo` of a packet, one at a time, against group `g` (primitives in lanes). Closest
/// hit: `hit` updated. Any hit: returns the lanes blocked within (t_min, hit.t).
template <class Float, bool any_hit, class K>
RT_INLINE std::uint32_t group_by_lanes(const LeafGroup<K>& g, PacketLanes<Float>& lanes, Hit<Float>& hit,
                                        const simd::Mask<Float>& todo) {
    alignas(64) float t[simd::lanes<Float>];
    alignas(64) std::int32_t id[simd::lanes<Float>];
    simd::store<Float>(t, hit.t);
    if constexpr (!any_hit) simd::store<Float>(id, hit.prim);
    std::uint32_t found = 0;
    simd::for_each_lane(todo, [&](int k) RT_INLINE_LAMBDA {
        const Ray<float> r = lanes.ray(k);
        if (one_ray_group<Float, any_hit, NoCounters>(g, lanes.template prepared<K>(k, r), r.t_min, t[k], id[k]))
            found |= 1u << k;
    });
    if constexpr (!any_hit) {
        hit.t = simd::load<Float>(t);
        hit.prim = simd::load<Float>(id);
    }
    return found;
}

/// The margin a primitive's box is padded by before a packet's bounds cull it: twice the
/// build's (bvh/build.cpp, `padded`: 1e-4 of the box's largest extent plus 4e-7 of the axis's
/// largest coordinate, then one ulp outward), so that the padded box contains the build's
/// padded box of the primitive, which holds every point a primitive test can report as a hit
/// (Ize 2013, with the build's margins). Doubling the margin covers the build's one ulp, since
/// that margin is at least 3 ulps of the coordinate.
template <class Float>
RT_INLINE void pad_for_cull(Vec3<Float>& lo, Vec3<Float>& hi) {
    using simd::fast_max;
    const Float extent = fast_max(fast_max(hi.x - lo.x, hi.y - lo.y), hi.z - lo.z);
    const Float base = Float(2e-4f) * extent;
    const auto pad = [&](Float& l, Float& h) RT_INLINE_LAMBDA {
        // max(|l|, |h|) as max(l, -l, h, -h): negation is exact
        const Float m = base + Float(8e-7f) * fast_max(fast_max(l, -l), fast_max(h, -h));
        l = l - m;
        h = h + m;
    };
    pad(lo.x, hi.x);
    pad(lo.y, hi.y);
    pad(lo.z, hi.z);
}

/// A kind whose leaf groups have boxes (geometry/group_boxes.h), so a packet's bounds can cull
/// their primitives (the triangles).
template <class Float, class K>
inline constexpr bool has_group_box = requires(const LeafGroup<K>& g, Vec3<Float>& v) { group_box<Float>(g, 0, v, v); };

/// Bit k set for each primitive k of `g` that some lane of the packet bounded by `b` may hit
/// before `t_far` (at least every lane's far distance): each primitive's box (group_box),
/// padded (pad_for_cull), against the bounds (packet_reaches). A superset of the primitives
/// some lane's own test hits. SIMD: primitives in lanes, a chunk (row_lanes) at a time: one
/// chunk at AVX2 and AVX-512.
template <class Float, class K>
[[nodiscard]] RT_INLINE std::uint32_t reached_primitives(const LeafGroup<K>& g, const PacketBounds& b, float t_far) {
    constexpr int step = row_lanes<Float>;
    std::uint32_t reached = 0;
    for (int c = 0; c < group_lanes; c += step) {
        if (c >= g.count) break;
        Vec3<Float> lo, hi;
        group_box<Float>(g, c, lo, hi);
        pad_for_cull(lo, hi);
        // The packet enters each box by its low plane where its direction is positive.
        if (b.near_row[0] != 0) std::swap(lo.x, hi.x);
        if (b.near_row[1] != 0) std::swap(lo.y, hi.y);
        if (b.near_row[2] != 0) std::swap(lo.z, hi.z);
        reached |= (simd::bitmask(packet_reaches<Float>(b, lo, hi, t_far)) & ((1u << step) - 1)) << c;
    }
    return reached & ((1u << g.count) - 1);
}

/// A packet against the groups of a leaf, the last kind first. SIMD: each primitive broadcast
/// to the lanes of `reach`, or, for a group that few lanes reach (by_lanes), each of those
/// lanes against the group's primitives in lanes (`lanes`); either way the same hits (the kinds'
/// two forms give the same bits, and ties go by `beats`). Closest hit with the packet's bounds
/// (`bounds` not null, `bounds_far` at least every live lane's far distance): a group's
/// primitives that no lane may reach (reached_primitives) are not tested. Closest hit: `hit`
/// updated. Any hit: lanes blocked within (t_min, hit.t) added to `blocked`.
template <class Float, bool any_hit, class Rays>
RT_INLINE void packet_leaf(const WideBvh& bvh, const LeafGroups& leaf, const Rays& rays, PacketLanes<Float>& lanes,
                           Hit<Float>& hit, simd::Mask<Float>& blocked, const PacketBounds* bounds, float bounds_far,
                           const simd::Mask<Float>& reach) {
    // A group holds at most wide_arity primitives, so a packet of more live lanes than this
    // broadcasts every group: one test per leaf, not one per kind (full packets pay no more).
    const bool few = by_lanes_factor * simd::popcount(reach) <= wide_arity;
    bool done = false;  // an any-hit packet whose lanes here are all blocked
    for_each_kind_reversed([&](auto kind) RT_INLINE_LAMBDA {
        using K = decltype(kind);
        const LeafGroup<K>& g = bvh.groups_of<K>()[std::size_t(leaf[kind_ordinal<K>])];
        if (g.count == 0 || done) return;
        std::uint32_t todo_prims = (1u << g.count) - 1;
        // Closest hit only: on shadow packets the cull paid on one terrain and cost as much on
        // the other (docs/benchmarks.md, "BVH traversal, session 8").
        if constexpr (!any_hit && has_group_box<Float, K>) {
            if (bounds != nullptr) {
                todo_prims = reached_primitives<Float>(g, *bounds, bounds_far);
                if (todo_prims == 0) return;
            }
        }
        if (few) {
            const simd::Mask<Float> todo = any_hit ? reach && !blocked : reach;
            const int n = simd::popcount(todo);
            if (n == 0) {
                done = true;
                return;
            }
            if (by_lanes<Float>(g.count, n)) {
                const std::uint32_t found = group_by_lanes<Float, any_hit>(g, lanes, hit, todo);
                if constexpr (any_hit) blocked = blocked || simd::from_bitmask<Float>(found);
                return;
            }
        }
        const auto& ray = slot<K>(rays);
        for (; todo_prims != 0; todo_prims &= todo_prims - 1) {
            const int k = __builtin_ctz(todo_prims);
            if constexpr (any_hit) {
                blocked = blocked || occludes(KindTests<K>::in_group(g, k), ray, hit.t, reach && !blocked);
            } else {
                (void)intersect(KindTests<K>::in_group(g, k), g.id[k], ray, hit, reach);
            }
        }
    });
}

/// packet_leaf without the packet's bounds (every primitive of a group tested).
template <class Float, bool any_hit, class Rays>
RT_INLINE void packet_leaf(const WideBvh& bvh, const LeafGroups& leaf, const Rays& rays, PacketLanes<Float>& lanes,
                           Hit<Float>& hit, simd::Mask<Float>& blocked, const simd::Mask<Float>& reach) {
    packet_leaf<Float, any_hit>(bvh, leaf, rays, lanes, hit, blocked, nullptr, 0.f, reach);
}

RT_ISA_END
}  // namespace rt
