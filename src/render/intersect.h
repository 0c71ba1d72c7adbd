// Closest-hit and any-hit queries against every primitive of the scene, one ray per lane.
#pragma once

#include "geometry/sphere.h"
#include "geometry/triangle.h"
#include "render/scene_data.h"

namespace rt {
RT_ISA_BEGIN

[[nodiscard]] inline SphereData sphere_at(const Spheres& s, std::size_t i) {
    return {Float3{s.cx[i], s.cy[i], s.cz[i]}, s.radius[i]};
}
[[nodiscard]] inline TriangleData triangle_at(const Triangles& t, std::size_t i) {
    return {Float3{t.ax[i], t.ay[i], t.az[i]}, Float3{t.bx[i], t.by[i], t.bz[i]}, Float3{t.cx[i], t.cy[i], t.cz[i]}};
}

/// The closest hit of each ray in `active`; lanes outside `active` come back as misses.
/// Primitive ids: sphere i is i, triangle j is (sphere count + j).
template <class Float>
[[nodiscard]] inline Hit<Float> intersect_closest(const SceneData& scene, const Ray<Float>& ray,
                                                  simd::Mask<Float> active) {
    Hit<Float> hit;
    if (simd::none(active)) return hit;
    const Spheres& s = *scene.spheres;
    for (std::size_t i = 0; i < s.size(); ++i) (void)intersect(sphere_at(s, i), std::int32_t(i), ray, hit, active);
    const Triangles& t = *scene.triangles;
    const auto first = std::int32_t(s.size());
    for (std::size_t j = 0; j < t.size(); ++j)
        (void)intersect(triangle_at(t, j), first + std::int32_t(j), ray, hit, active);
    return hit;
}

/// Lanes in `active` whose segment (t_min, t_max) is blocked by any primitive. Every object,
/// glass included, casts an opaque shadow (DESIGN.md).
template <class Float>
[[nodiscard]] inline simd::Mask<Float> occluded(const SceneData& scene, const Ray<Float>& ray, const Float& t_max,
                                                simd::Mask<Float> active) {
    simd::Mask<Float> blocked(false);
    const Spheres& s = *scene.spheres;
    for (std::size_t i = 0; i < s.size(); ++i) {
        blocked = blocked || occludes(sphere_at(s, i), ray, t_max, active && !blocked);
        if (simd::all(blocked || !active)) return blocked;  // SIMD: stop once every live lane is blocked
    }
    const Triangles& t = *scene.triangles;
    for (std::size_t j = 0; j < t.size(); ++j) {
        blocked = blocked || occludes(triangle_at(t, j), ray, t_max, active && !blocked);
        if (simd::all(blocked || !active)) return blocked;
    }
    return blocked;
}

RT_ISA_END
}  // namespace rt
