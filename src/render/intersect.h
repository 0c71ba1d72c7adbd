// Closest-hit and any-hit queries against the scene (through its BVH), one ray per lane.
#pragma once

#include "bvh/stream.h"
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

/// Whether the renderer traces its secondary queues by the stream traversal in `scene`: when
/// triangles outnumber spheres. Measured (docs/benchmarks.md, "Stream traversal, session 7"):
/// the stream won 1.2-1.4x on bunny_glass's secondary rays, whose packets diverge off the mesh,
/// and lost 5-10 % on the sphere scenes (spheres_2000, glass_heavy), whose reflected and refracted
/// packets stay coherent and whose sphere tests are cheap, so lanes a packet wastes cost little.
[[nodiscard]] inline bool stream_scene(const SceneData& scene) {
    const std::size_t spheres = scene.spheres != nullptr ? scene.spheres->size() : 0;
    return scene.triangles != nullptr && scene.triangles->size() > spheres;
}

/// Rays [i, i + W) of a ray set (t_min 0 where it has none).
template <class Float>
[[nodiscard]] RT_INLINE Ray<Float> stream_ray(const StreamRays& rays, int i) {
    const auto load = [i](const float* column) RT_INLINE_LAMBDA {
        if constexpr (simd::is_scalar<Float>) return column[i];
        else return Float::load_unaligned(column + i);
    };
    Ray<Float> r;
    r.org = {load(rays.ox), load(rays.oy), load(rays.oz)};
    r.dir = {load(rays.dx), load(rays.dy), load(rays.dz)};
    r.t_min = rays.t_min != nullptr ? load(rays.t_min) : Float(0.f);
    return r;
}

/// The closest hits of a set of rays (`rays`, columns readable to a multiple of the lane count
/// past `count`) by the stream traversal (bvh/stream.h), then the planes packet by packet: for
/// each ray i, (t[i], prim[i]) updated as intersect_closest would (t[i] the far end, prim[i]
/// no_hit on entry), the same bits. t and prim are written up to the same padding. Width 1:
/// ray by ray through intersect_closest.
template <class Float>
inline void intersect_closest_stream(const SceneData& scene, const StreamRays& rays, float* t, std::int32_t* prim,
                                     StreamWork& work) {
    constexpr int w = simd::lanes<Float>;
    if constexpr (simd::is_scalar<Float>) {
        for (int i = 0; i < rays.count; ++i) {
            const Ray<float> r = stream_ray<float>(rays, i);
            Hit<float> hit = bvh_closest<float>(scene.wide, r, true);
            if (scene.ids.planes() != 0) planes_closest(*scene.planes, scene.ids.count(), r, hit, true);
            if (beats<float>(hit.t, hit.prim, t[i], prim[i])) t[i] = hit.t, prim[i] = hit.prim;
        }
    } else {
        stream_closest<Float>(scene.wide, rays, t, prim, work);
        if (scene.ids.planes() == 0) return;
        for (int i = 0; i < rays.count; i += w) {
            const Ray<Float> r = stream_ray<Float>(rays, i);
            Hit<Float> hit;
            hit.t = Float::load_unaligned(t + i);
            hit.prim = simd::Int<Float>::load_unaligned(prim + i);
            planes_closest(*scene.planes, scene.ids.count(), r, hit, simd::first_lanes<Float>(rays.count - i));
            hit.t.store_unaligned(t + i);
            hit.prim.store_unaligned(prim + i);
        }
    }
}

/// Any hits of a set of rays (as intersect_closest_stream): blocked[i] = 1 if some primitive
/// blocks (t_min, t_max[i]), else 0, as occluded gives; written up to the same padding.
template <class Float>
inline void occluded_stream(const SceneData& scene, const StreamRays& rays, const float* t_max, std::int32_t* blocked,
                            StreamWork& work) {
    constexpr int w = simd::lanes<Float>;
    if constexpr (simd::is_scalar<Float>) {
        for (int i = 0; i < rays.count; ++i) {
            const Ray<float> r = stream_ray<float>(rays, i);
            blocked[i] = occluded<float>(scene, r, t_max[i], true) ? 1 : 0;
        }
    } else {
        using Int = simd::Int<Float>;
        stream_occluded<Float>(scene.wide, rays, t_max, blocked, work);
        if (scene.ids.planes() == 0) return;
        for (int i = 0; i < rays.count; i += w) {
            const Ray<Float> r = stream_ray<Float>(rays, i);
            const Int b = Int::load_unaligned(blocked + i);
            const simd::Mask<Float> live = simd::first_lanes<Float>(rays.count - i);
            const simd::Mask<Float> open = live && simd::float_mask<Float>(b == Int(0));
            if (simd::none(open)) continue;
            const simd::Mask<Float> hit = planes_occlude(*scene.planes, r, Float::load_unaligned(t_max + i), open);
            simd::select(hit, Int(1), b).store_unaligned(blocked + i);
        }
    }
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
