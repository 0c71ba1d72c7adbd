// The body of every ISA's probe kernels: included by exactly one translation unit per ISA (isa_<isa>.cpp here).
#pragma once

#include "core/camera.h"
#include "core/math.h"
#include "core/rng.h"
#include "geometry/sphere.h"
#include "geometry/triangle.h"
#include "probes/probes.h"
#include "render/intersect.h"
#include "shading/blinn_phong.h"
#include "shading/dielectric.h"
#include "shading/mirror.h"
#include "simd/compact.h"
#include "simd/lanes.h"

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

/// Keeps `found` in the lanes of `active` where it beats `hit`: nearer, or as near with a lower
/// id (the tie rule of `closer`, core/ray.h, with lane ids).
template <class Float>
inline void keep_closer(Hit<Float>& hit, const Hit<Float>& found, simd::Mask<Float> active) {
    // The tie rule (core/ray.h, beats), with lane ids.
    const simd::Mask<Float> better = active && simd::float_mask<Float>(found.prim != simd::Int<Float>(no_hit)) &&
                                     beats(found.t, found.prim, hit.t, hit.prim);
    hit.t = simd::select(better, found.t, hit.t);
    hit.prim = simd::select(better, found.prim, hit.prim);
}

template <class Float>
void closest_hits(const SceneData& scene, const ProbeRays& rays, const std::int32_t* active, ProbeHits hits) {
    probe_hits<Float>(rays, active, hits, [&](const Ray<Float>& ray, Hit<Float>& hit, simd::Mask<Float> m) {
        keep_closer(hit, intersect_closest(scene, ray, m), m);
    });
}

template <class Float>
void any_hits(const SceneData& scene, const ProbeRays& rays, const float* t_max, const std::int32_t* active_in,
              std::int32_t* occluded_out) {
    using Int = simd::Int<Float>;
    for (int i = 0; i < rays.count; i += simd::lanes<Float>) {
        const simd::Mask<Float> active =
            simd::first_lanes<Float>(rays.count - i) && simd::float_mask<Float>(simd::load<Float>(active_in + i) != Int(0));
        const simd::Mask<Float> blocked = occluded(scene, probe_ray<Float>(rays, i), simd::load<Float>(t_max + i), active);
        simd::store<Float>(occluded_out + i, simd::select(blocked, Int(1), Int(0)), active);
    }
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

/// The renderer's brute-force loop (brute_force_closest, render/intersect.h) over a scene view
/// of `spheres` and `triangles` alone: ids are the list index when the other list is empty.
template <class Float>
void list_hits(const Spheres& spheres, const Triangles& triangles, const ProbeRays& rays, const std::int32_t* active,
               ProbeHits hits) {
    SceneData scene;
    scene.spheres = &spheres;
    scene.triangles = &triangles;
    scene.primitives = PrimitiveSet{&spheres, &triangles};
    scene.ids = PrimIds(scene.primitives);
    probe_hits<Float>(rays, active, hits, [&](const Ray<Float>& ray, Hit<Float>& hit, simd::Mask<Float> m) {
        keep_closer(hit, brute_force_closest(scene, ray, m), m);
    });
}

template <class Float>
void sphere_list_hits(const Spheres& spheres, const ProbeRays& rays, const std::int32_t* active, ProbeHits hits) {
    static const Triangles none;
    list_hits<Float>(spheres, none, rays, active, hits);
}

template <class Float>
void triangle_list_hits(const Triangles& triangles, const ProbeRays& rays, const std::int32_t* active,
                        ProbeHits hits) {
    static const Spheres none;
    list_hits<Float>(none, triangles, rays, active, hits);
}

template <class Float>
void probe(Probe kernel, const float* const* in, float* const* out, const std::int32_t* active_in, int count) {
    using V = Vec3<Float>;
    using Int = simd::Int<Float>;
    static const CameraFrame camera = probe_camera();
    for (int i = 0; i < count; i += simd::lanes<Float>) {
        const simd::Mask<Float> active = simd::first_lanes<Float>(count - i) &&
                                         simd::float_mask<Float>(simd::load<Float>(active_in + i) != Int(0));
        const auto col = [&](int k) { return simd::load<Float>(in[k] + i); };
        const auto vec = [&](int k) { return V(col(k), col(k + 1), col(k + 2)); };
        const auto put = [&](int k, const Float& v) { simd::store<Float>(out[k] + i, v, active); };
        const auto put3 = [&](int k, const V& v) { put(k, v.x); put(k + 1, v.y); put(k + 2, v.z); };
        const auto flag = [](const simd::Mask<Float>& m) { return simd::select(m, Float(1.f), Float(0.f)); };
        const auto as_uint = [&](int k) { return simd::as_uint(simd::to_int(col(k))); };
        switch (kernel) {
            case Probe::exp: put(0, rt::exp(col(0))); break;
            case Probe::pow: put(0, rt::pow(col(0), col(1))); break;
            case Probe::schlick: put(0, schlick(col(0), col(1))); break;
            case Probe::beer: put3(0, beer(vec(0), col(3))); break;
            case Probe::reflect: put3(0, reflect(vec(0), vec(3))); break;
            case Probe::refract: {
                V t;
                const simd::Mask<Float> ok = refract(vec(0), vec(3), col(6), t);
                put3(0, t);
                put(3, flag(ok));
                break;
            }
            case Probe::blinn_phong:
                put3(0, blinn_phong(vec(0), vec(3), vec(6), V(col(9), col(9), col(9)), V(col(10), col(10), col(10)),
                                    col(11), V(col(12), col(12), col(12))));
                break;
            case Probe::hash: {
                alignas(64) float seed[simd::lanes<Float>];
                simd::store<Float>(seed, col(0));
                // SIMD: the seed is uniform per render: take it from the first lane.
                const auto h = hash4(std::uint32_t(seed[0]), as_uint(1), as_uint(2), std::uint32_t(in[3][i]));
                put(0, simd::as_float(simd::as_int(h)));
                break;
            }
            case Probe::camera_ray: {
                const Ray<Float> r = camera_ray(camera, col(0), col(1));
                put3(0, r.org);
                put3(3, r.dir);
                break;
            }
            case Probe::sample_offset: {
                const SamplerSpec spec{int(in[2][i]), int(in[3][i]), std::uint32_t(in[4][i])};
                Float u, v;
                sample_offset<Float>(spec, as_uint(0), as_uint(1), u, v);
                put(0, u);
                put(1, v);
                break;
            }
            case Probe::sphere_occludes: {
                Ray<Float> r{vec(0), vec(3), Float(0.f)};
                put(0, flag(occludes(SphereData{Float3{0, 0, 0}, 1.f}, r, col(6), active)));
                break;
            }
            case Probe::triangle_occludes: {
                Ray<Float> r{vec(0), vec(3), Float(0.f)};
                const TriangleData tri{Float3{0, 0, 0}, Float3{1, 0, 0}, Float3{0, 1, 0}};
                put(0, flag(occludes(tri, r, col(6), active)));
                break;
            }
        }
    }
}

template <class Float>
int compact(const float* in, std::uint32_t keep_bits, float* out) {
    constexpr int w = simd::lanes<Float>;
    alignas(64) float k[w];
    for (int i = 0; i < w; ++i) k[i] = (keep_bits >> i) & 1u ? 1.f : 0.f;
    const simd::Mask<Float> keep = simd::load<Float>(k) > Float(0.f);
    alignas(64) float v[w];
    for (int i = 0; i < w; ++i) v[i] = in[i];
    const int n = simd::compress_store<Float>(out, simd::load<Float>(v), keep);
    // bitmask and popcount must agree with the mask we built and with the count stored.
    if (simd::bitmask(keep) != (keep_bits & ((w == 32 ? 0u : (1u << w)) - 1u)) || simd::popcount(keep) != n) return -1;
    return n;
}

/// The table for lane type `Float`. constexpr, and the tables `constinit`: a table built at
/// start-up would run code compiled for its ISA before main, and an AVX-512 table initialiser
/// is SIGILL on a CPU without AVX-512.
template <class Float>
[[nodiscard]] constexpr ProbeKernels make_probe_kernels(simd::Isa isa) {
    return ProbeKernels{isa,
                        simd::lanes<Float>,
                        &closest_hits<Float>,
                        &any_hits<Float>,
                        &sphere_hits<Float>,
                        &triangle_hits<Float>,
                        &sphere_list_hits<Float>,
                        &triangle_list_hits<Float>,
                        &probe<Float>,
                        &compact<Float>};
}

RT_ISA_END
}  // namespace rt
