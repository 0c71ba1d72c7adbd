// Closest-hit and any-hit queries against the scene (through its BVH), one ray per lane.
#pragma once

#include "bvh/traverse.h"
#include "render/scene_data.h"

namespace rt {
RT_ISA_BEGIN

/// The closest hit of each ray in `active`; lanes outside `active` come back as misses.
/// Primitive ids: geometry/prim_id.h.
/// `Counters`: NoCounters, or the AOV counters (render/aov_counters.h).
template <class Float, class Counters = NoCounters>
[[nodiscard]] inline Hit<Float> intersect_closest(const SceneData& scene, const Ray<Float>& ray,
                                                  simd::Mask<Float> active) {
    if (simd::none(active)) return Hit<Float>();
    return bvh_closest<Float, Counters>(scene.wide, ray, active);
}

/// Lanes in `active` whose segment (t_min, t_max) is blocked by any primitive. Every object,
/// glass included, casts an opaque shadow (docs/scene-format.md, "Shadows").
template <class Float, class Counters = NoCounters>
[[nodiscard]] inline simd::Mask<Float> occluded(const SceneData& scene, const Ray<Float>& ray, const Float& t_max,
                                                simd::Mask<Float> active) {
    if (simd::none(active)) return active;
    return bvh_occluded<Float, Counters>(scene.wide, ray, t_max, active);
}

/// Reference: the closest hit by testing every primitive in id order (tests compare the BVH with it).
template <class Float>
[[nodiscard]] inline Hit<Float> brute_force_closest(const SceneData& scene, const Ray<Float>& ray,
                                                    simd::Mask<Float> active) {
    return brute_force_closest(scene.primitives, scene.ids, ray, active);
}

RT_ISA_END
}  // namespace rt
