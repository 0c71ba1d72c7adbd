// The intersection tests every primitive kind provides, per ISA (geometry/sphere.h, triangle.h).
#pragma once

#include "core/ray.h"
#include "geometry/kinds.h"

namespace rt {
RT_ISA_BEGIN

/// Per lane: the ray parameter of a hit, and whether there is one.
template <class Float>
struct LaneHits {
    Float t;
    simd::Mask<Float> valid;
};

/// A kind's tests, specialised in the kind's own file. Each specialisation provides:
/// - `One` and `static One one(const Ray<float>&)`: one ray, prepared once per traversal for
///   tests against leaf groups;
/// - `template <class Float> static simd::Mask<Float> group(const LeafGroup<K>&, int c, const One&,
///   const simd::Mask<Float>& live, Float& t)`: that ray against lanes c .. c + width of a group
///   (primitives in lanes; `live` the lanes that hold one, the others' answers are ignored):
///   the lanes it hits and their ray parameters t (a mask and an out-parameter, not a struct:
///   at width 1 GCC packs such a struct into one register and unpacks it in the leaf loop);
/// - `template <class Float> static P packet(const Ray<Float>&)`: rays in lanes prepared once per
///   packet for `intersect` / `occludes` against one broadcast primitive;
/// - `static Data in_group(const LeafGroup<K>&, int k)` and `static Data at(const K::Arrays&,
///   std::size_t i)`: one primitive, to broadcast to every lane.
/// Both forms run the same operations on the same values, so a ray and a primitive give the
/// same bits whichever is in the lanes. A kind may also provide the two-step broadcast test
/// the list scan stages ahead (`staged`, `staged_ray`, `meet`, `finish`: geometry/list_scan.h,
/// StagedTest; the spheres) or scan filtered (`filtered`: FilteredTest; the triangles).
template <class Kind>
struct KindTests;

RT_ISA_END
}  // namespace rt
