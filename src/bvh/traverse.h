// BVH traversal for one ray per lane: at width 1 a single-ray traversal, at width W a packet
// traversal that skips every subtree no live lane can hit (Wald, Slusallek, Benthin 2001; slab test
// made conservative as in Ize 2013, "Robust BVH ray traversal").
#pragma once

#include "bvh/bvh.h"
#include "core/assert.h"
#include "geometry/sphere.h"
#include "geometry/triangle.h"

namespace rt {
RT_ISA_BEGIN

/// Lanes in `active` whose segment (t_min, t_far] may meet the box of `node`. Never rejects a
/// lane that meets the box: the far distance is widened by 1 + 2 gamma(3) (Ize 2013).
template <class Float>
[[nodiscard]] inline simd::Mask<Float> hit_box(const BvhNode& node, const Ray<Float>& ray, const Vec3<Float>& inv,
                                               const Float& t_far, simd::Mask<Float> active) {
    const Float x0 = (Float(node.lo[0]) - ray.org.x) * inv.x, x1 = (Float(node.hi[0]) - ray.org.x) * inv.x;
    const Float y0 = (Float(node.lo[1]) - ray.org.y) * inv.y, y1 = (Float(node.hi[1]) - ray.org.y) * inv.y;
    const Float z0 = (Float(node.lo[2]) - ray.org.z) * inv.z, z1 = (Float(node.hi[2]) - ray.org.z) * inv.z;
    const Float near = simd::max(simd::max(simd::min(x0, x1), simd::min(y0, y1)),
                                 simd::max(simd::min(z0, z1), ray.t_min));
    const Float far = simd::min(simd::min(simd::max(x0, x1), simd::max(y0, y1)), simd::min(simd::max(z0, z1), t_far));
    return active && near <= far * Float(1.00000036f);
}

/// 1 / d per component; a (near) zero component becomes +-1e38, so that 0 * inv is 0, not NaN,
/// and any slab the origin is not inside ends beyond the float range of distances that matter
/// (|lo - o| * 1e38 overflows to inf above 3.4; below, it still exceeds 1e38 * |lo - o|).
template <class Float>
[[nodiscard]] inline Vec3<Float> safe_inverse(const Vec3<Float>& d) {
    const auto inv = [](const Float& c) {
        const Float big = simd::select(c < Float(0.f), Float(-1e38f), Float(1e38f));
        return simd::select(simd::abs(c) < Float(1e-38f), big, Float(1.f) / c);
    };
    return {inv(d.x), inv(d.y), inv(d.z)};
}

/// The primitives of a scene as the traversal sees them.
struct BvhScene {
    const Bvh* bvh;
    const Spheres* spheres;
    const Triangles* triangles;
};

[[nodiscard]] inline SphereData sphere_at(const Spheres& s, std::size_t i) {
    return {Float3{s.cx[i], s.cy[i], s.cz[i]}, s.radius[i]};
}
[[nodiscard]] inline TriangleData triangle_at(const Triangles& t, std::size_t i) {
    return {Float3{t.ax[i], t.ay[i], t.az[i]}, Float3{t.bx[i], t.by[i], t.bz[i]}, Float3{t.cx[i], t.cy[i], t.cz[i]}};
}

/// Visits, nearer child first (by the first live lane's direction), every leaf whose box some
/// lane of `live()` can reach with its current far distance `far()`, calling leaf(first, count).
template <class Float, class Live, class Far, class Leaf>
inline void traverse(const Bvh& bvh, const Ray<Float>& ray, Live&& live, Far&& far, Leaf&& leaf) {
    if (bvh.nodes.empty()) return;
    const Vec3<Float> inv = safe_inverse(ray.dir);
    std::int32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const BvhNode& node = bvh.nodes[std::size_t(stack[--top])];
        const simd::Mask<Float> active = live();
        if (simd::none(active)) return;
        const simd::Mask<Float> reach = hit_box(node, ray, inv, far(), active);
        if (simd::none(reach)) continue;  // SIMD: no live lane can hit anything below
        if (node.count > 0) {
            leaf(node.first, int(node.count), reach);
            continue;
        }
        const int lead = __builtin_ctz(simd::bitmask(reach));
        const float d = node.axis == 0 ? simd::lane(ray.dir.x, lead)
                      : node.axis == 1 ? simd::lane(ray.dir.y, lead) : simd::lane(ray.dir.z, lead);
        RT_ASSERT(top + 2 <= 128);
        // Push the far child first so the near one is visited first.
        stack[top++] = d < 0.f ? node.first : node.first + 1;
        stack[top++] = d < 0.f ? node.first + 1 : node.first;
    }
}

/// Closest hit through the BVH; the same hit (primitive and t bits) as testing every primitive.
template <class Float>
[[nodiscard]] inline Hit<Float> bvh_closest(const BvhScene& s, const Ray<Float>& ray, simd::Mask<Float> active) {
    Hit<Float> hit;
    const auto n_spheres = std::int32_t(s.spheres->size());
    const std::int32_t* prims = s.bvh->prims.data();
    const TriangleRay<Float> tri_ray = prepare_triangle_ray(ray);  // once per ray, not per triangle
    traverse<Float>(
        *s.bvh, ray, [&] { return active; }, [&] { return hit.t; },
        [&](std::int32_t first, int count, const simd::Mask<Float>& reach) {
            for (int k = 0; k < count; ++k) {
                const std::int32_t id = prims[first + k];
                if (id < n_spheres) {
                    (void)intersect(sphere_at(*s.spheres, std::size_t(id)), id, ray, hit, reach);
                } else {
                    (void)intersect(triangle_at(*s.triangles, std::size_t(id - n_spheres)), id, tri_ray, hit, reach);
                }
            }
        });
    return hit;
}

/// Lanes of `active` whose segment (t_min, t_max) is blocked by some primitive.
template <class Float>
[[nodiscard]] inline simd::Mask<Float> bvh_occluded(const BvhScene& s, const Ray<Float>& ray, const Float& t_max,
                                                    simd::Mask<Float> active) {
    simd::Mask<Float> blocked(false);
    const auto n_spheres = std::int32_t(s.spheres->size());
    const std::int32_t* prims = s.bvh->prims.data();
    const TriangleRay<Float> tri_ray = prepare_triangle_ray(ray);
    traverse<Float>(
        *s.bvh, ray, [&] { return active && !blocked; }, [&] { return t_max; },
        [&](std::int32_t first, int count, const simd::Mask<Float>& reach) {
            for (int k = 0; k < count; ++k) {
                const std::int32_t id = prims[first + k];
                const simd::Mask<Float> open = reach && !blocked;
                if (id < n_spheres) {
                    blocked = blocked || occludes(sphere_at(*s.spheres, std::size_t(id)), ray, t_max, open);
                } else {
                    blocked = blocked || occludes(triangle_at(*s.triangles, std::size_t(id - n_spheres)), tri_ray, t_max, open);
                }
            }
        });
    return blocked;
}

RT_ISA_END
}  // namespace rt
