// Closest-hit and any-hit queries against the scene (through its BVH), one ray per lane.
#pragma once

#include "bvh/traverse.h"
#include "render/scene_data.h"

namespace rt {
RT_ISA_BEGIN

/// The closest hit of each ray in `active`; lanes outside `active` come back as misses.
/// Primitive ids: sphere i is i, triangle j is (sphere count + j).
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
    Hit<Float> hit;
    const Spheres& s = *scene.spheres;
    for (std::size_t i = 0; i < s.size(); ++i) (void)intersect(sphere_at(s, i), std::int32_t(i), ray, hit, active);
    const Triangles& t = *scene.triangles;
    const auto first = std::int32_t(s.size());
    for (std::size_t j = 0; j < t.size(); ++j)
        (void)intersect(triangle_at(t, j), first + std::int32_t(j), ray, hit, active);
    return hit;
}

RT_ISA_END
}  // namespace rt
