// Ray-plane intersection (FoCG 4.4 implicit surfaces: (p - p0).n = 0): rays in lanes against one broadcast
// plane, and one ray against a group of planes in lanes (the plane kind's tests; its data: geometry/planes.h).
#pragma once

#include "geometry/kind_tests.h"
#include "geometry/leaf_group.h"
#include "geometry/list_scan.h"
#include "geometry/planes.h"

namespace rt {
RT_ISA_BEGIN

/// A plane broadcast to every lane: a point on it and its unit normal.
struct PlaneData {
    Float3 point, normal;
};

/// The ray parameter t = ((p0 - o).n) / (d.n) of the line's crossing with the plane, and the
/// lanes where it crosses at all (d.n != 0: a ray parallel to the plane misses, even one lying
/// in it). One body for both forms below, so a ray and a plane give the same bits whichever
/// is in the lanes.
template <class Float>
RT_INLINE simd::Mask<Float> plane_t(const Vec3<Float>& point, const Vec3<Float>& normal, const Vec3<Float>& org,
                                    const Vec3<Float>& dir, Float& t) {
    const Float den = dot(dir, normal);
    t = dot(point - org, normal) / den;
    return den != Float(0.f);
}

/// Nearest hit of each ray with plane `pl` (id `prim`): lanes in `active` whose crossing in
/// (t_min, hit.t) is closer (see `closer`) are updated; returns those lanes.
template <class Float, IdOrder order = IdOrder::any>
[[nodiscard]] RT_INLINE simd::Mask<Float> intersect(const PlaneData& pl, std::int32_t prim, const Ray<Float>& ray,
                                                    Hit<Float>& hit, simd::Mask<Float> active) {
    Float t(0.f);
    active = active && plane_t(Vec3<Float>(pl.point), Vec3<Float>(pl.normal), ray.org, ray.dir, t);
    active = active && t > ray.t_min && closer<Float, order>(hit, t, prim);
    hit.t = simd::select(active, t, hit.t);
    hit.prim = simd::select(active, simd::Int<Float>(prim), hit.prim);
    return active;
}

/// Any hit in (t_min, t_max): true for lanes in `active` that the plane blocks.
template <class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> occludes(const PlaneData& pl, const Ray<Float>& ray, const Float& t_max,
                                                   simd::Mask<Float> active) {
    Float t(0.f);
    active = active && plane_t(Vec3<Float>(pl.point), Vec3<Float>(pl.normal), ray.org, ray.dir, t);
    return active && t > ray.t_min && t < t_max;
}

[[nodiscard]] inline PlaneData plane_at(const Planes& p, std::size_t i) {
    return {Float3{p.px[i], p.py[i], p.pz[i]}, Float3{p.nx[i], p.ny[i], p.nz[i]}};
}

template <>
struct KindTests<PlaneKind> {
    /// One ray for group tests: its origin, direction and t_min.
    struct One {
        float org[3], dir[3], t_min;
    };
    [[nodiscard]] RT_INLINE static One one(const Ray<float>& ray) {
        return {{ray.org.x, ray.org.y, ray.org.z}, {ray.dir.x, ray.dir.y, ray.dir.z}, ray.t_min};
    }

    /// SIMD: the ray broadcast, planes c .. c + width of the group in lanes.
    template <class Float>
    [[nodiscard]] RT_INLINE static simd::Mask<Float> group(const LeafGroup<PlaneKind>& g, int c, const One& r,
                                                           const simd::Mask<Float>& /*live*/, Float& t) {
        const Vec3<Float> point{simd::load_row<Float>(g.v[0] + c), simd::load_row<Float>(g.v[1] + c),
                                simd::load_row<Float>(g.v[2] + c)};
        const Vec3<Float> normal{simd::load_row<Float>(g.v[3] + c), simd::load_row<Float>(g.v[4] + c),
                                 simd::load_row<Float>(g.v[5] + c)};
        const Vec3<Float> org{Float(r.org[0]), Float(r.org[1]), Float(r.org[2])};
        const Vec3<Float> dir{Float(r.dir[0]), Float(r.dir[1]), Float(r.dir[2])};
        return plane_t(point, normal, org, dir, t);
    }

    /// Rays in lanes need no preparation for planes.
    template <class Float>
    [[nodiscard]] RT_INLINE static const Ray<Float>& packet(const Ray<Float>& ray) {
        return ray;
    }
    [[nodiscard]] RT_INLINE static PlaneData in_group(const LeafGroup<PlaneKind>& g, int k) {
        return {{g.v[0][k], g.v[1][k], g.v[2][k]}, {g.v[3][k], g.v[4][k], g.v[5][k]}};
    }
    [[nodiscard]] static PlaneData at(const Planes& p, std::size_t i) { return plane_at(p, i); }
};

/// Every plane of `planes` (ids first_id + i) against the rays in `active`, closest hit:
/// `hit` updated by the tie rule, so a plane at the distance of a BVH primitive loses to it
/// (plane ids are the highest). The per-query list of the unbounded kind (render/intersect.h).
template <class Float>
RT_INLINE void planes_closest(const Planes& planes, std::int32_t first_id, const Ray<Float>& ray, Hit<Float>& hit,
                              const simd::Mask<Float>& active) {
    closest_in_list<PlaneKind>(planes, first_id, KindTests<PlaneKind>::packet(ray), hit, active);
}

/// Lanes of `active` whose segment (t_min, t_max) some plane of `planes` blocks.
template <class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> planes_occlude(const Planes& planes, const Ray<Float>& ray,
                                                         const Float& t_max, simd::Mask<Float> active) {
    return occluded_in_list<PlaneKind>(planes, KindTests<PlaneKind>::packet(ray), t_max, active);
}

RT_ISA_END
}  // namespace rt
