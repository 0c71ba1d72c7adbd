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
/// exit: docs/benchmarks.md, "Primitive kernels, kern session 6" and "session 7". They are
/// staged with it: StagedTest below.)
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

/// Kinds whose broadcast test comes in two steps, the first giving the lanes that can hit
/// (KindTests<K>::staged): the spheres. `KindTests<K>::staged_ready(arrays)` says whether the
/// list has what the steps read (else the plain scan runs), `staged_at(arrays, i)` is primitive
/// i as they read it, `staged_ray(ray)` prepares the rays once per list; `meet(prim, staged,
/// active, a, b)` is the first step (two rows of lanes into `a`, `b`; returns the lanes of
/// `active` that can hit), `finish<Float, order>(a, b, id, staged, hit, meets)` the second, for
/// the lanes of `meets`.
template <class K>
concept StagedTest = requires { requires KindTests<K>::staged; };

/// Pairs of primitives whose first steps the staged scan has computed ahead of the pair it
/// finishes: two at 16 lanes (32 vector registers), one at 4 and 8 (16 registers; two pairs
/// ahead ran slower at AVX2).
template <class Float>
inline constexpr std::size_t staged_pairs_ahead = simd::lanes<Float> >= 16 ? 2 : 1;

/// closest_in_list for kinds with a two-step test (StagedTest), on two hit records (even and
/// odd primitives) as the plain scan, with the second step skipped where no lane meets the
/// primitive. SIMD: software-pipelined: the first steps of the pair i + 2 staged_pairs_ahead
/// come before the branches on pair i. The branch on whether some lane meets a primitive goes
/// either way about half the time on rays in random order. Computed in the same iteration, the
/// first step that decides it is a chain of about 25 dependent cycles (loads, subtractions,
/// products, sums, a compare), so the branch resolved late; when it was mispredicted, the first
/// steps after it were thrown away and computed again from the start, each next branch waiting
/// for its own chain. Staged ahead, the branch's input is ready when it issues, and the first
/// steps issued before it survive a misprediction (docs/benchmarks.md, "Primitive kernels,
/// session 9"). The same bits as intersect (KindTests<K>::finish: for spheres, sphere_closer).
template <class K, class Float, class Prepared>
RT_INLINE void closest_in_list_staged(const typename K::Arrays& arrays, std::int32_t first_id, const Prepared& ray,
                                      Hit<Float>& hit, const simd::Mask<Float>& active) {
    using T = KindTests<K>;
    const std::size_t n = K::size(arrays);
    const auto staged = T::staged_ray(ray);
    const auto meet = [&](std::size_t k, Float& a, Float& b) RT_INLINE_LAMBDA {
        return T::meet(T::staged_at(arrays, k), staged, active, a, b);
    };
    struct Step {
        Float a = Float(0.f), b = Float(0.f);
        simd::Mask<Float> m = simd::Mask<Float>(false);
    };
    const auto finish = [&](std::size_t k, const Step& p, Hit<Float>& h) RT_INLINE_LAMBDA {
        // SIMD: skips the second step only when every lane missed.
        if (simd::any(p.m))
            T::template finish<Float, IdOrder::rising>(p.a, p.b, first_id + std::int32_t(k), staged, h, p.m);
    };
    // SIMD: the records are locals, `hit` is written once at the end (see closest_in_list).
    Hit<Float> even = hit;
    std::size_t i = 0;
    if (n >= 2) {
        Hit<Float> odd = even;
        // The first steps of the pair i in p0 (even primitive), p1 (odd) and, `ahead` = 2, of the
        // pair i + 2 in p2, p3.
        constexpr std::size_t ahead = staged_pairs_ahead<Float>;
        static_assert(ahead == 1 || ahead == 2);
        Step p0, p1, p2, p3, p4, p5;
        p0.m = meet(0, p0.a, p0.b), p1.m = meet(1, p1.a, p1.b);
        if constexpr (ahead == 2)
            if (n >= 4) p2.m = meet(2, p2.a, p2.b), p3.m = meet(3, p3.a, p3.b);
        // The first steps of the pair i + 2 ahead into (ne, no), then pair i's second steps from (fe, fo).
        const auto advance = [&](std::size_t j, const Step& fe, const Step& fo, Step& ne, Step& no) RT_INLINE_LAMBDA {
            ne.m = meet(j + 2 * ahead, ne.a, ne.b), no.m = meet(j + 2 * ahead + 1, no.a, no.b);
            finish(j, fe, even);
            finish(j + 1, fo, odd);
        };
        // SIMD: unrolled by the ahead + 1 pairs in flight, each filling the slots the one before
        // it freed: no copies from slot to slot.
        if constexpr (ahead == 2) {
            for (; i + 9 < n; i += 6) {
                advance(i, p0, p1, p4, p5);
                advance(i + 2, p2, p3, p0, p1);
                advance(i + 4, p4, p5, p2, p3);
            }
        } else {
            for (; i + 5 < n; i += 4) {
                advance(i, p0, p1, p2, p3);
                advance(i + 2, p2, p3, p0, p1);
            }
        }
        for (; i + 2 * ahead + 1 < n; i += 2) {
            advance(i, p0, p1, p4, p5);
            if constexpr (ahead == 2) p0 = p2, p1 = p3, p2 = p4, p3 = p5;
            else p0 = p4, p1 = p5;
        }
        finish(i, p0, even);
        finish(i + 1, p1, odd);
        i += 2;
        if constexpr (ahead == 2)
            if (i + 1 < n) {
                finish(i, p2, even);
                finish(i + 1, p3, odd);
                i += 2;
            }
        const simd::Mask<Float> odd_wins = beats(odd.t, odd.prim, even.t, even.prim);
        even.t = simd::select(odd_wins, odd.t, even.t);
        even.prim = simd::select(odd_wins, odd.prim, even.prim);
    }
    if (i < n) {
        Step p;
        p.m = meet(i, p.a, p.b);
        finish(i, p, even);
    }
    hit = even;
}

/// Every primitive of kind `K` in `arrays` (ids first_id + i) against the rays of `active`,
/// closest hit: `hit` updated by the tie rule. `ray` is the kind's preparation of the rays
/// (KindTests<K>::packet). Every id already in `hit` must be below first_id (no_hit is), so the
/// ids rise along the scan and each test decides by distance alone (IdOrder::rising, core/ray.h).
template <class K, class Float, class Prepared>
RT_INLINE void closest_in_list(const typename K::Arrays& arrays, std::int32_t first_id, const Prepared& ray,
                               Hit<Float>& hit, const simd::Mask<Float>& active) {
    const std::size_t n = K::size(arrays);
    // An empty list changes no hit: return before the kind prepares the rays (for triangles,
    // KindTests<TriangleKind>::scan's shear, three divisions per packet).
    if (n == 0) return;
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
    if constexpr (StagedTest<K>)
        if (KindTests<K>::staged_ready(arrays)) return closest_in_list_staged<K>(arrays, first_id, ray, hit, active);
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
