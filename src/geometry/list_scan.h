// One kind's list of primitives scanned in id order, closest and any hit: the brute-force loop
// (geometry/all_kinds.h) and the unbounded kinds' per-query loop (geometry/plane.h) are this one body.
#pragma once

#include <cstddef>
#include <cstdint>

#include "geometry/kind_tests.h"

namespace rt {
RT_ISA_BEGIN

/// Every primitive of kind `K` in `arrays` (ids first_id + i) against the rays of `active`,
/// closest hit: `hit` updated by the tie rule. `ray` is the kind's preparation of the rays
/// (KindTests<K>::packet). Every id already in `hit` must be below first_id (no_hit is), so the
/// ids rise along the scan and each test decides by distance alone (IdOrder::rising, core/ray.h).
template <class K, class Float, class Prepared>
RT_INLINE void closest_in_list(const typename K::Arrays& arrays, std::int32_t first_id, const Prepared& ray,
                               Hit<Float>& hit, const simd::Mask<Float>& active) {
    const std::size_t n = K::size(arrays);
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
