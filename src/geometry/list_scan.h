// One kind's list of primitives scanned in id order, closest and any hit: the brute-force loop
// (geometry/all_kinds.h) and the unbounded kinds' per-query loop (geometry/plane.h) are this one body.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

#include "geometry/kind_tests.h"

namespace rt {
RT_ISA_BEGIN

/// Kinds whose broadcast test comes in two stages (KindTests<K>::first, second: the part before
/// the test's long-latency operation, and the rest, which gives the lanes hit after t_min): the
/// triangles. (Spheres are not: scanned so, without their early exit, they ran no faster and
/// executed a quarter more instructions, docs/benchmarks.md, "Primitive kernels, kern session 6".)
template <class K, class Float, class Prepared>
concept StagedTest = requires(const typename K::Arrays& arrays, const Prepared& ray, const simd::Mask<Float>& m,
                              Float& t) {
    KindTests<K>::template second<Float>(KindTests<K>::template first<Float>(KindTests<K>::at(arrays, 0), ray, m),
                                         ray, t);
};

/// The second stage of one primitive's test (id `id`, first stage `stage`) merged into `hit`:
/// what `intersect` does for the lanes whose best distance is not -inf, without its early exit
/// when no lane meets the primitive (a mask of no lanes changes nothing).
template <class K, class Float, class Prepared, class Stage>
RT_INLINE void finish_closest(const Stage& stage, std::int32_t id, const Prepared& ray, Hit<Float>& hit) {
    Float t;
    const simd::Mask<Float> found =
        KindTests<K>::template second<Float>(stage, ray, t) && closer<Float, IdOrder::rising>(hit, t, id);
    hit.t = simd::select(found, t, hit.t);
    hit.prim = simd::select(found, simd::Int<Float>(id), hit.prim);
}

/// closest_in_list for kinds with a two-stage test and at least two primitives.
template <class K, class Float, class Prepared>
RT_INLINE void closest_in_list_staged(const typename K::Arrays& arrays, std::int32_t first_id, const Prepared& ray,
                                      Hit<Float>& hit, const simd::Mask<Float>& active) {
    using T = KindTests<K>;
    const std::size_t n = K::size(arrays);
    // SIMD: lanes outside `active` scan with a best distance of -inf, which no t beats (NaN
    // neither), and get their own back at the end: no mask of `active` on every primitive's
    // chain. Two hit records, over the even and the odd primitives, as in closest_in_list.
    const Float kept_t = hit.t;
    hit.t = simd::select(active, hit.t, Float(-std::numeric_limits<float>::infinity()));
    Hit<Float> odd = hit;
    // SIMD: software-pipelined: the first stage of primitives i + 2, i + 3 is issued before the
    // second stage (the triangle's division) of i, i + 1, so that the out-of-order window holds
    // independent work rather than one primitive's whole dependent chain (docs/benchmarks.md,
    // "Primitive kernels, kern session 6").
    auto even_stage = T::template first<Float>(T::at(arrays, 0), ray, active);
    auto odd_stage = T::template first<Float>(T::at(arrays, 1), ray, active);
    std::size_t i = 0;
    for (; i + 3 < n; i += 2) {
        const auto next_even = T::template first<Float>(T::at(arrays, i + 2), ray, active);
        const auto next_odd = T::template first<Float>(T::at(arrays, i + 3), ray, active);
        const std::int32_t id = first_id + std::int32_t(i);
        finish_closest<K>(even_stage, id, ray, hit);
        finish_closest<K>(odd_stage, id + 1, ray, odd);
        even_stage = next_even;
        odd_stage = next_odd;
    }
    finish_closest<K>(even_stage, first_id + std::int32_t(i), ray, hit);
    finish_closest<K>(odd_stage, first_id + std::int32_t(i) + 1, ray, odd);
    i += 2;
    const simd::Mask<Float> odd_wins = beats(odd.t, odd.prim, hit.t, hit.prim);
    hit.t = simd::select(odd_wins, odd.t, hit.t);
    hit.prim = simd::select(odd_wins, odd.prim, hit.prim);
    if (i < n) {
        const auto last = T::template first<Float>(T::at(arrays, i), ray, active);
        finish_closest<K>(last, first_id + std::int32_t(i), ray, hit);
    }
    hit.t = simd::select(active, hit.t, kept_t);
}

/// Every primitive of kind `K` in `arrays` (ids first_id + i) against the rays of `active`,
/// closest hit: `hit` updated by the tie rule. `ray` is the kind's preparation of the rays
/// (KindTests<K>::packet). Every id already in `hit` must be below first_id (no_hit is), so the
/// ids rise along the scan and each test decides by distance alone (IdOrder::rising, core/ray.h).
template <class K, class Float, class Prepared>
RT_INLINE void closest_in_list(const typename K::Arrays& arrays, std::int32_t first_id, const Prepared& ray,
                               Hit<Float>& hit, const simd::Mask<Float>& active) {
    const std::size_t n = K::size(arrays);
    if constexpr (StagedTest<K, Float, Prepared>) {
        if (n >= 2) {
            // A kind may hand the scan a more specific preparation (KindTests<TriangleKind>::scan).
            if constexpr (requires { KindTests<K>::scan(ray, [](const auto&) {}); })
                KindTests<K>::scan(ray, [&](const auto& r) RT_INLINE_LAMBDA {
                    closest_in_list_staged<K>(arrays, first_id, r, hit, active);
                });
            else
                closest_in_list_staged<K>(arrays, first_id, ray, hit, active);
            return;
        }
    }
    std::size_t i = 0;
    if (n >= 2) {
        // SIMD: two hit records, over the even and the odd primitives, so that two independent
        // compare-and-blend chains are in flight instead of one through every primitive; each
        // sees rising ids. Merged by the whole tie rule, they give the (distance, id) minimum
        // that one record would.
        Hit<Float> odd = hit;
        for (; i + 1 < n; i += 2) {
            const std::int32_t id = first_id + std::int32_t(i);
            (void)intersect<Float, IdOrder::rising>(KindTests<K>::at(arrays, i), id, ray, hit, active);
            (void)intersect<Float, IdOrder::rising>(KindTests<K>::at(arrays, i + 1), id + 1, ray, odd, active);
        }
        const simd::Mask<Float> odd_wins = beats(odd.t, odd.prim, hit.t, hit.prim);
        hit.t = simd::select(odd_wins, odd.t, hit.t);
        hit.prim = simd::select(odd_wins, odd.prim, hit.prim);
    }
    if (i < n) (void)intersect<Float, IdOrder::rising>(KindTests<K>::at(arrays, i), first_id + std::int32_t(i), ray, hit, active);
}

/// Lanes of `active` whose segment (t_min, t_max) some primitive of kind `K` in `arrays` blocks;
/// stops once every lane of `active` is blocked.
template <class K, class Float, class Prepared>
[[nodiscard]] RT_INLINE simd::Mask<Float> occluded_in_list(const typename K::Arrays& arrays, const Prepared& ray,
                                                           const Float& t_max, simd::Mask<Float> active) {
    simd::Mask<Float> blocked(false);
    for (std::size_t i = 0; i < K::size(arrays) && simd::any(active && !blocked); ++i)
        blocked = blocked || occludes(KindTests<K>::at(arrays, i), ray, t_max, active && !blocked);
    return blocked;
}

RT_ISA_END
}  // namespace rt
