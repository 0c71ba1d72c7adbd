// Ray-sphere intersection, one ray per lane against one broadcast sphere (FoCG 4.4.1).
#pragma once

#include "core/ray.h"

namespace rt {
RT_ISA_BEGIN

/// A sphere broadcast to every lane.
struct SphereData {
    Float3 center;
    float radius;
};

/// Nearest hit of each ray with sphere `s` (id `prim`); `ray.dir` must be unit length, so the
/// quadratic's `a` is 1 and its half-b form is `h = d.(c - e)`.
/// Lanes in `active` whose hit in (t_min, hit.t) is closer (see `closer`) are updated;
/// returns those lanes.
template <class Float>
[[nodiscard]] inline simd::Mask<Float> intersect(const SphereData& s, std::int32_t prim, const Ray<Float>& ray,
                                                 Hit<Float>& hit, simd::Mask<Float> active) {
    const Vec3<Float> oc = Vec3<Float>(s.center) - ray.org;
    const Float h = dot(ray.dir, oc);
    const Float disc = h * h - (dot(oc, oc) - Float(s.radius * s.radius));
    active = active && disc >= Float(0.f);
    if (simd::none(active)) return active;  // SIMD: skips sqrt only when every lane missed
    const Float root = simd::sqrt(disc);
    const Float near = h - root;
    const Float t = simd::select(near > ray.t_min, near, h + root);
    active = active && t > ray.t_min && closer(hit, t, prim);
    hit.t = simd::select(active, t, hit.t);
    hit.prim = simd::select(active, simd::Int<Float>(prim), hit.prim);
    return active;
}

/// Any hit in (t_min, t_max): true for lanes in `active` that the sphere blocks.
template <class Float>
[[nodiscard]] inline simd::Mask<Float> occludes(const SphereData& s, const Ray<Float>& ray, const Float& t_max,
                                                simd::Mask<Float> active) {
    const Vec3<Float> oc = Vec3<Float>(s.center) - ray.org;
    const Float h = dot(ray.dir, oc);
    const Float disc = h * h - (dot(oc, oc) - Float(s.radius * s.radius));
    active = active && disc >= Float(0.f);
    if (simd::none(active)) return active;
    const Float root = simd::sqrt(disc);
    const Float near = h - root;
    const Float t = simd::select(near > ray.t_min, near, h + root);
    return active && t > ray.t_min && t < t_max;
}

/// Outward unit normal at a point p on the sphere: normalize(p - center).
template <class Float>
[[nodiscard]] inline Vec3<Float> sphere_normal(const Vec3<Float>& center, const Vec3<Float>& p) {
    return normalize(p - center);
}

RT_ISA_END
}  // namespace rt
