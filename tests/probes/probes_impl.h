// The body of every ISA's probe kernels: included by exactly one translation unit per ISA (isa_<isa>.cpp here).
#pragma once

#include <limits>

#include "core/camera.h"
#include "core/math.h"
#include "core/rng.h"
#include "geometry/sphere.h"
#include "geometry/triangle.h"
#include "probes/probes.h"
#include "render/film.h"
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

/// The per-thread StreamWork, or one of `piece_rays` rays and `arena_ids` ids if those are set.
template <class Stage>
inline void with_stream_work(int piece_rays, int arena_ids, Stage&& stage) {
    if (piece_rays == 0) return stage(stream_work());
    StreamWork work;
    work.reserve(piece_rays, arena_ids);
    stage(work);
}

template <class Float>
void stream_closest_hits(const SceneData& scene, const ProbeRays& rays, ProbeHits hits, int piece_rays,
                         int arena_ids) {
    const StreamRays s{rays.ox, rays.oy, rays.oz, rays.dx, rays.dy, rays.dz, nullptr, rays.count};
    with_stream_work(piece_rays, arena_ids,
                     [&](StreamWork& work) { intersect_closest_stream<Float>(scene, s, hits.t, hits.prim, work); });
}

template <class Float>
void stream_any_hits(const SceneData& scene, const ProbeRays& rays, const float* t_max, std::int32_t* occluded_out,
                     int piece_rays, int arena_ids) {
    const StreamRays s{rays.ox, rays.oy, rays.oz, rays.dx, rays.dy, rays.dz, nullptr, rays.count};
    with_stream_work(piece_rays, arena_ids,
                     [&](StreamWork& work) { occluded_stream<Float>(scene, s, t_max, occluded_out, work); });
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

/// The ceiling of sphere_list_hits (benchmarks only, not a closest-hit query): the arithmetic of
/// sphere_t (geometry/sphere.h: sphere_meet, sphere_root) and a distance compare per ray and
/// sphere, on four packets at once, with nothing else: no active flags, no ids, no early exit,
/// no tie rule. Writes each ray's nearest t. `rays.count` must be a multiple of 4 x lanes.
template <class Float>
void sphere_list_ceiling(const Spheres& s, const ProbeRays& rays, float* t_out) {
    constexpr int w = simd::lanes<Float>, packets = 4;
    const std::size_t n = s.size();
    for (int i = 0; i < rays.count; i += packets * w) {
        Ray<Float> ray[packets];
        Float best[packets];
        for (int p = 0; p < packets; ++p) {
            ray[p] = probe_ray<Float>(rays, i + p * w);
            best[p] = Float(std::numeric_limits<float>::infinity());
        }
        for (std::size_t j = 0; j < n; ++j) {
            const Vec3<Float> center{Float(s.cx[j]), Float(s.cy[j]), Float(s.cz[j])};
            const Float radius2(s.radius[j] * s.radius[j]);
            for (int p = 0; p < packets; ++p) {
                const SphereMeet<Float> m = sphere_meet(center, radius2, ray[p].org, ray[p].dir);
                simd::Mask<Float> ahead;
                const Float t = sphere_root(m, ray[p].t_min, ahead);
                best[p] = simd::select(m.meets && ahead && t < best[p], t, best[p]);
            }
        }
        for (int p = 0; p < packets; ++p) simd::store<Float>(t_out + i + p * w, best[p]);
    }
}

/// The ceiling of triangle_list_hits (benchmarks only, not a closest-hit query): the arithmetic
/// of the watertight test (geometry/triangle.h, watertight_sheared) and a distance compare per
/// ray and triangle, on four packets at once, with nothing else: no double-precision fallback,
/// no active flags, no ids, no tie rule, and the first packet's axis permutation for all four
/// (the benchmark's rays share one). Writes each ray's nearest t. `rays.count` must be a
/// multiple of 4 x lanes.
template <class Float>
void triangle_list_ceiling(const Triangles& tris, const ProbeRays& rays, float* t_out) {
    constexpr int w = simd::lanes<Float>, packets = 4;
    const std::size_t n = tris.size();
    const Float zero(0.f);
    for (int i = 0; i < rays.count; i += packets * w) {
        TriangleRay<Float> r[packets];
        Float best[packets];
        for (int p = 0; p < packets; ++p) {
            r[p] = prepare_triangle_ray(probe_ray<Float>(rays, i + p * w));
            best[p] = Float(std::numeric_limits<float>::infinity());
        }
        const int kx = r[0].kx, ky = r[0].ky, kz = r[0].kz;
        for (std::size_t j = 0; j < n; ++j) {
            const float v[3][3] = {{tris.ax[j], tris.ay[j], tris.az[j]},
                                   {tris.bx[j], tris.by[j], tris.bz[j]},
                                   {tris.cx[j], tris.cy[j], tris.cz[j]}};
            const float vk[3][3] = {{v[0][kx], v[0][ky], v[0][kz]}, {v[1][kx], v[1][ky], v[1][kz]},
                                    {v[2][kx], v[2][ky], v[2][kz]}};
            for (int p = 0; p < packets; ++p) {
                const auto rel = [&](int k) {
                    return Vec3<Float>{Float(vk[k][0]) - r[p].org_k.x, Float(vk[k][1]) - r[p].org_k.y,
                                       Float(vk[k][2]) - r[p].org_k.z};
                };
                const Vec3<Float> a = rel(0), b = rel(1), c = rel(2);
                const Float ax = a.x - r[p].sx * a.z, ay = a.y - r[p].sy * a.z;
                const Float bx = b.x - r[p].sx * b.z, by = b.y - r[p].sy * b.z;
                const Float cx = c.x - r[p].sx * c.z, cy = c.y - r[p].sy * c.z;
                const Float u = cx * by - cy * bx, v_ = ax * cy - ay * cx, w_ = bx * ay - by * ax;
                const simd::Mask<Float> inside =
                    (u >= zero && v_ >= zero && w_ >= zero) || (u <= zero && v_ <= zero && w_ <= zero);
                const Float det = u + v_ + w_;
                const Float t = (u * (r[p].sz * a.z) + v_ * (r[p].sz * b.z) + w_ * (r[p].sz * c.z)) / det;
                best[p] = simd::select(inside && det != zero && t > r[p].t_min && t < best[p], t, best[p]);
            }
        }
        for (int p = 0; p < packets; ++p) simd::store<Float>(t_out + i + p * w, best[p]);
    }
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
            case Probe::zero_or_nan: put(0, flag(simd::zero_or_nan(col(0)))); break;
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

template <class Float>
void fixed32(const float* in, std::int64_t* out, int count) {
    constexpr int w = simd::lanes<Float>;
    for (int i = 0; i < count; i += w) {
        alignas(64) std::int64_t v[w];
        // SIMD: the partial packet's padding lanes are converted from 0 (inside the contract).
        const Float x = simd::select(simd::first_lanes<Float>(count - i), simd::load<Float>(in + i), Float(0.f));
        simd::store_fixed32<Float>(v, x);
        for (int k = 0; k < w && i + k < count; ++k) out[i + k] = v[k];
    }
}

template <class Float>
void deposit_lanes(FilmTile& film, const std::int32_t* pixel, const float* r, const float* g, const float* b,
                   const std::int32_t* active_in, int count) {
    using Int = simd::Int<Float>;
    for (int i = 0; i < count; i += simd::lanes<Float>) {
        const simd::Mask<Float> active =
            simd::first_lanes<Float>(count - i) && simd::float_mask<Float>(simd::load<Float>(active_in + i) != Int(0));
        const Vec3<Float> c(simd::load<Float>(r + i), simd::load<Float>(g + i), simd::load<Float>(b + i));
        deposit<Float>(film, simd::load<Float>(pixel + i), c, active);
    }
}

template <class Float>
void lane_max_16_rows(const float* rows, float* out) {
    Float v[16];
    for (int n = 0; n < 16; ++n) v[n] = simd::load<Float>(rows + n * simd::lanes<Float>);
    simd::lane_max_16<Float>(v, out);
}

template <class Float>
bool packet_bounds(const float* const* in, std::uint32_t live, const int* near_row, float* out) {
    Ray<Float> ray;
    ray.org = {simd::load<Float>(in[0]), simd::load<Float>(in[1]), simd::load<Float>(in[2])};
    ray.dir = {simd::load<Float>(in[3]), simd::load<Float>(in[4]), simd::load<Float>(in[5])};
    ray.t_min = simd::load<Float>(in[6]);
    PacketBounds b{};  // unspecified where bound_packet returns false
    const bool finite = bound_packet(ray, safe_inverse(ray.dir), simd::from_bitmask<Float>(live), near_row, b);
    for (int a = 0; a < 3; ++a) {
        out[a] = b.o_near[a], out[3 + a] = b.o_far[a], out[6 + a] = b.inv_lo[a], out[9 + a] = b.inv_hi[a];
    }
    out[12] = b.t_min;
    return finite;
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
                        &stream_closest_hits<Float>,
                        &stream_any_hits<Float>,
                        &sphere_hits<Float>,
                        &triangle_hits<Float>,
                        &sphere_list_hits<Float>,
                        &triangle_list_hits<Float>,
                        &sphere_list_ceiling<Float>,
                        &triangle_list_ceiling<Float>,
                        &probe<Float>,
                        &compact<Float>,
                        &fixed32<Float>,
                        &deposit_lanes<Float>,
                        &lane_max_16_rows<Float>,
                        &packet_bounds<Float>};
}

RT_ISA_END
}  // namespace rt
