// One kind's list of primitives scanned in id order, closest and any hit: the brute-force loop
// (geometry/all_kinds.h) and the unbounded kinds' per-query loop (geometry/plane.h) are this one body.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

#include "geometry/kind_tests.h"

namespace rt {
RT_ISA_BEGIN

/// Kinds whose broadcast test comes in two stages and is scanned filtered
/// (KindTests<K>::filtered): the triangles. (Spheres are not: scanned so, they ran no faster at
/// AVX-512 and executed a quarter more instructions at AVX2; nor pipelined without their early
/// exit: docs/benchmarks.md, "Primitive kernels, kern session 6" and "session 7".)
/// `KindTests<K>::first_kept(prim, ray, live, row)` keeps the first stage's values in
/// `stage_rows` rows of lanes at `row` and returns every lane the primitive can hit;
/// `second_kept(row, ray, t)` finishes the test from them: the lanes hit after t_min, and t.
template <class K>
concept FilteredTest = requires { requires KindTests<K>::filtered; };

/// Primitives per block of the filtered scan: the first stages of a block are kept on the stack.
inline constexpr std::size_t filter_block = 32;

/// closest_in_list for kinds with a filtered two-stage test (FilteredTest), in blocks of
/// filter_block primitives: the first stage of every primitive of the block, kept with its id
/// when some lane of `active` can hit it, then the second stage (the triangle's division) of
/// the kept ones in id order. SIMD: no branch per primitive on whether a lane is inside it: the
/// kept count grows by that bit instead, and the second loop, whose divisions are independent
/// of each other, runs over the kept ones only (docs/benchmarks.md, "Primitive kernels, session 7").
template <class K, class Float, class Prepared>
RT_INLINE void closest_in_list_filtered(const typename K::Arrays& arrays, std::int32_t first_id,
                                        const Prepared& ray, Hit<Float>& hit, const simd::Mask<Float>& active) {
    using T = KindTests<K>;
    const std::size_t n = K::size(arrays);
    // SIMD: lanes outside `active` scan with a best distance of -inf, which no t beats (NaN
    // neither), and get their own back at the end: no mask of `active` on every primitive's
    // chain. Two hit records over the kept primitives taken alternately, each in rising id order.
    // (The records are locals and `hit` is written once at the end, as in closest_in_list.)
    Hit<Float> even = hit;
    even.t = simd::select(active, hit.t, Float(-std::numeric_limits<float>::infinity()));
    Hit<Float> odd = even;
    constexpr std::size_t row = std::size_t(T::stage_rows) * std::size_t(simd::lanes<Float>);
    alignas(64) float stage[filter_block * row];
    std::int32_t id[filter_block];
    const auto finish = [&](std::size_t k, Hit<Float>& h) RT_INLINE_LAMBDA {
        Float t;
        const simd::Mask<Float> found =
            T::template second_kept<Float>(stage + k * row, ray, t) && closer<Float, IdOrder::rising>(h, t, id[k]);
        h.t = simd::select(found, t, h.t);
        h.prim = simd::select(found, simd::Int<Float>(id[k]), h.prim);
    };
    for (std::size_t start = 0; start < n; start += filter_block) {
        const std::size_t end = n - start < filter_block ? n : start + filter_block;
        std::size_t kept = 0;
        for (std::size_t i = start; i < end; ++i) {
            const bool keep = simd::any(T::template first_kept<Float>(T::at(arrays, i), ray, active, stage + kept * row) && active);
            id[kept] = first_id + std::int32_t(i);
            kept += std::size_t(keep);
        }
        std::size_t k = 0;
        for (; k + 1 < kept; k += 2) {
            finish(k, even);
            finish(k + 1, odd);
        }
        if (k < kept) finish(k, even);
    }
    const simd::Mask<Float> odd_wins = beats(odd.t, odd.prim, even.t, even.prim);
    hit.t = simd::select(active, simd::select(odd_wins, odd.t, even.t), hit.t);
    hit.prim = simd::select(odd_wins, odd.prim, even.prim);
}

/// Every primitive of kind `K` in `arrays` (ids first_id + i) against the rays of `active`,
/// closest hit: `hit` updated by the tie rule. `ray` is the kind's preparation of the rays
/// (KindTests<K>::packet). Every id already in `hit` must be below first_id (no_hit is), so the
/// ids rise along the scan and each test decides by distance alone (IdOrder::rising, core/ray.h).
template <class K, class Float, class Prepared>
RT_INLINE void closest_in_list(const typename K::Arrays& arrays, std::int32_t first_id, const Prepared& ray,
                               Hit<Float>& hit, const simd::Mask<Float>& active) {
    const std::size_t n = K::size(arrays);
    if constexpr (FilteredTest<K>) {
        // A kind may hand the scan a more specific preparation (KindTests<TriangleKind>::scan).
        if constexpr (requires { KindTests<K>::scan(ray, [](const auto&) {}); })
            KindTests<K>::scan(ray, [&](const auto& r) RT_INLINE_LAMBDA {
                closest_in_list_filtered<K>(arrays, first_id, r, hit, active);
            });
        else
            closest_in_list_filtered<K>(arrays, first_id, ray, hit, active);
        return;
    }
    std::size_t i = 0;
    // SIMD: the records are locals, `hit` is written once at the end: updated through the
    // reference, the record went to memory at every hit (a 64-byte store per hit at AVX-512).
    Hit<Float> even = hit;
    if (n >= 2) {
        // SIMD: two hit records, over the even and the odd primitives, so that two independent
        // compare-and-blend chains are in flight instead of one through every primitive; each
        // sees rising ids. Merged by the whole tie rule, they give the (distance, id) minimum
        // that one record would.
        Hit<Float> odd = even;
        for (; i + 1 < n; i += 2) {
            const std::int32_t id = first_id + std::int32_t(i);
            (void)intersect<Float, IdOrder::rising>(KindTests<K>::at(arrays, i), id, ray, even, active);
            (void)intersect<Float, IdOrder::rising>(KindTests<K>::at(arrays, i + 1), id + 1, ray, odd, active);
        }
        const simd::Mask<Float> odd_wins = beats(odd.t, odd.prim, even.t, even.prim);
        even.t = simd::select(odd_wins, odd.t, even.t);
        even.prim = simd::select(odd_wins, odd.prim, even.prim);
    }
    if (i < n) (void)intersect<Float, IdOrder::rising>(KindTests<K>::at(arrays, i), first_id + std::int32_t(i), ray, even, active);
    hit = even;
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
