// The boxes of a leaf group's primitives, a chunk of lanes at a time, as the kind's box()
// makes them (geometry/triangles.h): for culling a group's primitives against a packet's
// bounds before its per-lane tests (bvh/leaf.h). Triangles only: a sphere's broadcast test
// costs less than its share of the cull (docs/benchmarks.md, "BVH traversal, session 8").
#pragma once

#include "core/vec3.h"
#include "geometry/triangles.h"
#include "simd/lanes.h"

namespace rt {
RT_ISA_BEGIN

/// Lanes c .. c + width of triangle group `g`: the least and greatest vertex coordinate on
/// each axis (TriangleKind::box, bit for bit: min and max are exact). SIMD: primitives in lanes.
template <class Float>
RT_INLINE void group_box(const LeafGroup<TriangleKind>& g, int c, Vec3<Float>& lo, Vec3<Float>& hi) {
    const auto row = [&](int r) RT_INLINE_LAMBDA { return simd::load_row<Float>(g.v[r] + c); };
    const auto box_axis = [&](int a, Float& l, Float& h) RT_INLINE_LAMBDA {
        const Float va = row(a), vb = row(3 + a), vc = row(6 + a);
        l = simd::fast_min(simd::fast_min(va, vb), vc);
        h = simd::fast_max(simd::fast_max(va, vb), vc);
    };
    box_axis(0, lo.x, hi.x);
    box_axis(1, lo.y, hi.y);
    box_axis(2, lo.z, hi.z);
}

RT_ISA_END
}  // namespace rt
