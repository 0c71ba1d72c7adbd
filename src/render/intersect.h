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
    Hit<Float> hit = bvh_closest<Float, Counters>(scene.wide, ray, active);
    // Planes (unbounded, outside the BVH) after the traversal: their ids are the highest, so
    // the tie rule gives the same hit in either order. A scene without planes pays this branch.
    if (scene.ids.planes() != 0) planes_closest(*scene.planes, scene.ids.count(), ray, hit, active);
    return hit;
}

/// Lanes in `active` whose segment (t_min, t_max) is blocked by any primitive. Every object,
/// glass included, casts an opaque shadow (docs/scene-format.md, "Shadows").
template <class Float, class Counters = NoCounters>
[[nodiscard]] inline simd::Mask<Float> occluded(const SceneData& scene, const Ray<Float>& ray, const Float& t_max,
                                                simd::Mask<Float> active) {
    if (simd::none(active)) return active;
    simd::Mask<Float> blocked = bvh_occluded<Float, Counters>(scene.wide, ray, t_max, active);
    if (scene.ids.planes() != 0) blocked = blocked || planes_occlude(*scene.planes, ray, t_max, active && !blocked);
    return blocked;
}

/// Reference: the closest hit by testing every primitive in id order (tests compare the BVH with it).
template <class Float>
[[nodiscard]] inline Hit<Float> brute_force_closest(const SceneData& scene, const Ray<Float>& ray,
                                                    simd::Mask<Float> active) {
    Hit<Float> hit = brute_force_closest(scene.primitives, scene.ids, ray, active);
    if (scene.ids.planes() != 0) planes_closest(*scene.planes, scene.ids.count(), ray, hit, active);
    return hit;
}

RT_ISA_END
}  // namespace rt
