// Leaf intersectors: a leaf's groups of every kind against one ray or a packet, closest or any hit.
// The kinds come from the registration list (geometry/kinds.h) and their tests from their own
// files; nothing here names a kind.
#pragma once

#include <algorithm>
#include <tuple>

#include "bvh/walk.h"
#include "geometry/all_kinds.h"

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
    typename KindTests<K>::One value_{};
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

/// One ray (`ray`, its preparations in `rays`) against the groups of a leaf (SIMD: primitives in
/// lanes), the last kind first. Closest hit (`any_hit` false): (t, id) updated in place, `t` the
/// segment's far end so far; returns false. Any hit: returns true if something blocks
/// (t_min, t). Counters::tests(n) counts the primitives tested (n per chunk of a group).
template <class Float, bool any_hit, class Counters = NoCounters>
RT_INLINE bool one_ray_leaf(const WideBvh& bvh, const LeafGroups& leaf, const Ray<float>& ray, OneRays& rays,
                            float& t, std::int32_t& id) {
    const float t_min = ray.t_min;
    constexpr int step = row_lanes<Float>;
    const simd::Mask<Float> live = row_mask<Float>();
    bool blocked = false;
    for_each_kind_reversed([&](auto kind) RT_INLINE_LAMBDA {
        using K = decltype(kind);
        const std::int32_t gi = leaf[kind_ordinal<K>];
        if (gi == 0 || blocked) return;
        const LeafGroup<K>& g = bvh.groups_of<K>()[std::size_t(gi)];
        const auto& prepared = slot<K>(rays).get(ray);
        for (int c = 0; c < g.count && !blocked; c += step) {
            if constexpr (counting<Counters>) Counters::tests(std::min(step, g.count - c));
            Float t_hit;
            const simd::Mask<Float> hits = KindTests<K>::template group<Float>(g, c, prepared, live, t_hit);
            const simd::Mask<Float> ahead = live && hits && t_hit > Float(t_min);
            if constexpr (any_hit) blocked = simd::any(ahead && t_hit < Float(t));
            else merge_closest<Float>(ahead && t_hit <= Float(t), t_hit, g.id + c, t, id);
        }
    });
    return blocked;
}

/// A packet against the groups of a leaf (SIMD: each primitive broadcast to the lanes of `reach`),
/// the last kind first. Closest hit: `hit` updated. Any hit: lanes blocked within
/// (t_min, hit.t) added to `blocked`.
template <class Float, bool any_hit, class Rays>
RT_INLINE void packet_leaf(const WideBvh& bvh, const LeafGroups& leaf, const Rays& rays, Hit<Float>& hit,
                           simd::Mask<Float>& blocked, const simd::Mask<Float>& reach) {
    for_each_kind_reversed([&](auto kind) RT_INLINE_LAMBDA {
        using K = decltype(kind);
        const LeafGroup<K>& g = bvh.groups_of<K>()[std::size_t(leaf[kind_ordinal<K>])];
        const auto& ray = slot<K>(rays);
        for (int k = 0; k < g.count; ++k) {
            if constexpr (any_hit)
                blocked = blocked || occludes(KindTests<K>::in_group(g, k), ray, hit.t, reach && !blocked);
            else
                (void)intersect(KindTests<K>::in_group(g, k), g.id[k], ray, hit, reach);
        }
    });
}

RT_ISA_END
}  // namespace rt
