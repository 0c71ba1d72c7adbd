// Every primitive kind's tests in one include, and the brute-force closest hit over all kinds.
// (The kinds themselves are listed in geometry/kinds.h.)
#pragma once

#include "geometry/list_scan.h"
#include "geometry/prim_id.h"
// One include per kind of PrimitiveKinds:
#include "geometry/plane.h"
#include "geometry/sphere.h"
#include "geometry/triangle.h"

namespace rt {
RT_ISA_BEGIN

/// The closest hit of each ray in `active` by testing every primitive, kind by kind in id
/// order: the reference the BVH's answers are checked against (same primitive, same t bits).
template <class Float>
[[nodiscard]] inline Hit<Float> brute_force_closest(const PrimitiveSet& set, const PrimIds& ids,
                                                    const Ray<Float>& ray, simd::Mask<Float> active) {
    Hit<Float> hit;
    for_each_kind([&](auto kind) {
        using K = decltype(kind);
        closest_in_list<K>(arrays_of<K>(set), ids.encode<K>(0), KindTests<K>::packet(ray), hit, active);
    });
    return hit;
}

RT_ISA_END
}  // namespace rt
