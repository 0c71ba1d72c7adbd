// Ray<Float> and Hit<Float>: e + t d per lane (FoCG 4.3), and the closest hit found so far.
#pragma once

#include <cstdint>
#include <limits>

#include "core/vec3.h"

namespace rt {
RT_ISA_BEGIN

/// One ray per lane: points e + t d for t in (t_min, hit.t). `dir` is unit length.
template <class Float>
struct Ray {
    Vec3<Float> org, dir;
    Float t_min = Float(0.f);
};

/// The id of no primitive (ids of primitives: geometry/prim_id.h).
inline constexpr std::int32_t no_hit = -1;

/// Closest hit so far, per lane. `prim` is no_hit while nothing is hit; `t` starts at t_max.
/// Equal distances go to the lower primitive id, so the answer never depends on the order
/// primitives are visited in.
template <class Float>
struct Hit {
    Float t = Float(std::numeric_limits<float>::infinity());
    simd::Int<Float> prim = simd::Int<Float>(no_hit);
};

/// The tie rule of every closest-hit query, the one place it is written: a candidate at
/// distance `t` with id `id` beats the best so far (best_t, best_id) if it is nearer, or as
/// near with a lower id. Per lane for lanes, or for one candidate at width 1.
/// SIMD: the id compare is made first, so the compare against the current best distance comes
/// last in the mask chain.
template <class Float>
[[nodiscard]] inline simd::Mask<Float> beats(const Float& t, const simd::Int<Float>& id, const Float& best_t,
                                             const simd::Int<Float>& best_id) {
    const simd::Mask<Float> lower_id = simd::float_mask<Float>(id < best_id);
    return (t < best_t) || ((t == best_t) && lower_id);
}

/// The order in which a closest-hit loop meets its candidates. `any`: ids in any order (a BVH
/// leaf, whose ids come in the traversal's order): the whole rule of `beats`. `rising`: every
/// candidate's id is above every id in the hit record (a list scanned in id order,
/// geometry/list_scan.h). Then `id < best_id` is false, so `beats` is `t < best_t`: one compare
/// decides (tests/kernels_test.cpp checks that both give the same mask).
enum class IdOrder { any, rising };

/// Lanes where a candidate at distance `t` with id `prim` beats `hit` (the rule of `beats`),
/// for candidates met in `order`.
template <class Float, IdOrder order = IdOrder::any>
[[nodiscard]] inline simd::Mask<Float> closer(const Hit<Float>& hit, const Float& t, std::int32_t prim) {
    // A lane with no hit yet has prim == no_hit (-1), which no id is below: a candidate
    // exactly at t_max is rejected, as (t_min, t_max) is open.
    // SIMD: in rising order the hit record's id drops out of the chain that carries it from
    // one primitive to the next: one compare into a mask instead of three and two mask ops.
    if constexpr (order == IdOrder::rising) return t < hit.t;
    else return beats(t, simd::Int<Float>(prim), hit.t, hit.prim);
}

RT_ISA_END
}  // namespace rt
