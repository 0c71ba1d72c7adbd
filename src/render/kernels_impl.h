// The body of every ISA's kernel table: included by exactly one translation unit per ISA.
#pragma once

#include "render/kernels.h"
#include "render/tile.h"
#include "render/wavefront.h"

namespace rt {
RT_ISA_BEGIN

template <class Float>
[[nodiscard]] inline Ray<Float> probe_ray(const ProbeRays& rays, int i) {
    Ray<Float> r;
    r.org = {simd::load<Float>(rays.ox + i), simd::load<Float>(rays.oy + i), simd::load<Float>(rays.oz + i)};
    r.dir = {simd::load<Float>(rays.dx + i), simd::load<Float>(rays.dy + i), simd::load<Float>(rays.dz + i)};
    r.t_min = Float(0.f);
    return r;
}

/// Runs `test(ray, hit, active)` over all rays in packets; stores hits of active lanes only.
template <class Float, class Test>
inline void probe_hits(const ProbeRays& rays, const std::int32_t* active_in, ProbeHits hits, Test&& test) {
    using Int = simd::Int<Float>;
    for (int i = 0; i < rays.count; i += simd::lanes<Float>) {
        // SIMD: the last packet runs with a partial mask, never a scalar tail loop.
        const simd::Mask<Float> active =
            simd::first_lanes<Float>(rays.count - i) && simd::float_mask<Float>(simd::load<Float>(active_in + i) != Int(0));
        Hit<Float> hit;
        hit.t = simd::load<Float>(hits.t + i);
        hit.prim = simd::load<Float>(hits.prim + i);
        test(probe_ray<Float>(rays, i), hit, active);
        simd::store<Float>(hits.t + i, hit.t, active);
        simd::store<Float>(hits.prim + i, hit.prim, active);
    }
}

template <class Float>
void render_tile(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters) {
    if (mode == Mode::wavefront) {
        render_tile_wavefront<Float>(scene, film, counters);
    } else {
        render_tile_whitted<Float>(scene, film, counters);
    }
}

template <class Float>
void closest_hits(const SceneData& scene, const ProbeRays& rays, const std::int32_t* active, ProbeHits hits) {
    probe_hits<Float>(rays, active, hits, [&](const Ray<Float>& ray, Hit<Float>& hit, simd::Mask<Float> m) {
        const Hit<Float> h = intersect_closest(scene, ray, m);
        const simd::Mask<Float> better = m && simd::float_mask<Float>(h.prim != simd::Int<Float>(no_hit)) &&
                                         closer(hit, h.t, 0) ;
        hit.t = simd::select(better, h.t, hit.t);
        hit.prim = simd::select(better, h.prim, hit.prim);
    });
}

template <class Float>
void sphere_hits(const Float3& center, float radius, const ProbeRays& rays, const std::int32_t* active,
                 ProbeHits hits) {
    const SphereData s{center, radius};
    probe_hits<Float>(rays, active, hits, [&](const Ray<Float>& ray, Hit<Float>& hit, simd::Mask<Float> m) {
        (void)intersect(s, 0, ray, hit, m);
    });
}

template <class Float>
void triangle_hits(const Float3& a, const Float3& b, const Float3& c, const ProbeRays& rays,
                   const std::int32_t* active, ProbeHits hits) {
    const TriangleData tri{a, b, c};
    probe_hits<Float>(rays, active, hits, [&](const Ray<Float>& ray, Hit<Float>& hit, simd::Mask<Float> m) {
        (void)intersect(tri, 0, ray, hit, m);
    });
}

template <class Float>
void math(int which, const float* x, const float* y, float* out, int count) {
    for (int i = 0; i < count; i += simd::lanes<Float>) {
        const Float a = simd::load<Float>(x + i), b = simd::load<Float>(y + i);
        const Float r = which == 0 ? rt::exp(a) : which == 1 ? rt::pow(a, b) : schlick(a, b);
        simd::store<Float>(out + i, r);
    }
}

/// The table for lane type `Float`.
template <class Float>
[[nodiscard]] inline Kernels make_kernels(simd::Isa isa) {
    return Kernels{isa,           simd::lanes<Float>,     &render_tile<Float>, &closest_hits<Float>,
                   &sphere_hits<Float>, &triangle_hits<Float>, &math<Float>};
}

RT_ISA_END
}  // namespace rt
