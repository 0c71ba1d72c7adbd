// The probe kernels: the lane kernels and queries of the renderer, per ISA, for tests and benchmarks only.
#pragma once

#include <cstdint>

#include "core/camera.h"
#include "core/float3.h"
#include "render/scene_data.h"
#include "simd/isa.h"

namespace rt {

struct FilmTile;

/// Rays in SoA form for the probe entry points; every array holds `count` values, padded to a
/// multiple of 16 and 64-byte aligned.
struct ProbeRays {
    const float *ox, *oy, *oz, *dx, *dy, *dz;
    int count;
};
/// Closest-hit results: in/out distance and primitive id per ray.
struct ProbeHits {
    float* t;
    std::int32_t* prim;
};

/// Lane kernels exposed for lane-equivalence tests and benchmarks. Columns, in -> out:
enum class Probe {
    exp,           ///< x -> exp(x)
    pow,           ///< x, p -> x^p
    schlick,       ///< cos, ior -> R
    beer,          ///< ar, ag, ab, t -> exp(-a t) per channel (3 outputs)
    reflect,       ///< dx, dy, dz, nx, ny, nz -> rx, ry, rz
    refract,       ///< dx, dy, dz, nx, ny, nz, eta -> tx, ty, tz, refracts (1 or 0)
    blinn_phong,   ///< nx, ny, nz, lx, ly, lz, dx, dy, dz, kd, ks, p, I (grey) -> r, g, b
    hash,          ///< seed, pixel, sample, dimension (as floats holding integers < 2^24) -> bits as float (bit cast)
    camera_ray,    ///< px, py (image-plane point) -> ox, oy, oz, dx, dy, dz; uses the probe camera
    sample_offset, ///< pixel, sample (integers as floats), kind, strata, seed -> u, v
    sphere_occludes,    ///< ray (6) + t_max -> 1 or 0, against the unit sphere at the origin
    triangle_occludes,  ///< ray (6) + t_max -> 1 or 0, against triangle (0,0,0) (1,0,0) (0,1,0)
    zero_or_nan,        ///< x -> 1 where x is +0, -0 or NaN, else 0 (simd::zero_or_nan)
};

/// The fixed camera of Probe::camera_ray: eye (0,0,5) looking at the origin, fov_y 60, 64x48.
[[nodiscard]] CameraFrame probe_camera();

/// What one ISA's probe translation unit (tests/probes/isa_<isa>.cpp, compiled with the
/// product's flags for that ISA) provides. All functions are thread-safe.
struct ProbeKernels {
    simd::Isa isa;
    int lanes;
    /// Closest hit of each ray against every primitive of `scene` (through its BVH, as the
    /// renderer does), in packets of `lanes`; lanes where active[i] == 0 are left untouched.
    void (*closest_hits)(const SceneData& scene, const ProbeRays& rays, const std::int32_t* active, ProbeHits hits);
    /// Any hit of each ray within (0, t_max[i]) through the scene's BVH: occluded[i] = 1 or 0,
    /// for lanes where active[i] != 0 (others untouched).
    void (*any_hits)(const SceneData& scene, const ProbeRays& rays, const float* t_max, const std::int32_t* active,
                     std::int32_t* occluded);
    /// The same two queries over all `rays.count` rays at once by the stream traversal
    /// (render/intersect.h, intersect_closest_stream and occluded_stream) with a StreamWork of
    /// `piece_rays` rays and `arena_ids` list ids (0, 0: the per-thread default, stream_work()).
    void (*stream_closest_hits)(const SceneData& scene, const ProbeRays& rays, ProbeHits hits, int piece_rays,
                                int arena_ids);
    void (*stream_any_hits)(const SceneData& scene, const ProbeRays& rays, const float* t_max, std::int32_t* occluded,
                            int piece_rays, int arena_ids);
    /// Ray-sphere test of each ray against one sphere (id 0), updating `hits` where closer.
    void (*sphere_hits)(const Float3& center, float radius, const ProbeRays& rays, const std::int32_t* active,
                        ProbeHits hits);
    /// Ray-triangle test of each ray against one triangle (id 0), updating `hits` where closer.
    void (*triangle_hits)(const Float3& a, const Float3& b, const Float3& c, const ProbeRays& rays,
                          const std::int32_t* active, ProbeHits hits);
    /// Each ray against every sphere / triangle of a list (ids = list index) by the renderer's
    /// brute-force loop (render/intersect.h, brute_force_closest): the kernels' own throughput.
    /// SIMD: the hit record stays in registers across the list, as in a BVH leaf.
    void (*sphere_list_hits)(const Spheres& spheres, const ProbeRays& rays, const std::int32_t* active, ProbeHits hits);
    void (*triangle_list_hits)(const Triangles& triangles, const ProbeRays& rays, const std::int32_t* active,
                               ProbeHits hits);
    /// Benchmarks only: the ceilings of the two list kernels on this core, their arithmetic on four
    /// packets at once and nothing else (tests/probes/probes_impl.h says what is left out); each
    /// ray's nearest t to `t_out`. `rays.count` must be a multiple of 4 x lanes.
    void (*sphere_list_ceiling)(const Spheres& spheres, const ProbeRays& rays, float* t_out);
    void (*triangle_list_ceiling)(const Triangles& triangles, const ProbeRays& rays, float* t_out);
    /// Runs one lane kernel element-wise over SoA columns (see Probe for each layout), in
    /// packets with the last one partial; outputs of lanes where active[i] == 0 are not written.
    void (*probe)(Probe kernel, const float* const* in, float* const* out, const std::int32_t* active, int count);
    /// Compaction probe: writes the lanes of in[0 .. lanes) selected by bit mask `keep` to `out`,
    /// in order, through simd::compress_store; returns the count (also checks bitmask/popcount).
    int (*compact)(const float* in, std::uint32_t keep, float* out);
    /// simd::store_fixed32 over `count` values (each in [0, 2^30]) in packets, the last one
    /// partial (its lanes past `count` not written). `in` is padded to a multiple of 16 and 64-byte aligned.
    void (*fixed32)(const float* in, std::int64_t* out, int count);
    /// render/film.h's `deposit` in packets of `lanes`, the last one partial: lane i adds
    /// (r, g, b)[i] to pixel[i] of `film` where active[i] != 0, lanes in order. Every array is
    /// padded to a multiple of 16 and 64-byte aligned.
    void (*deposit)(FilmTile& film, const std::int32_t* pixel, const float* r, const float* g, const float* b,
                    const std::int32_t* active, int count);
    /// simd::lane_max_16: out[n] = the largest of rows[n * lanes .. (n + 1) * lanes), n < 16.
    /// `rows` and `out` are 64-byte aligned.
    void (*lane_max_16)(const float* rows, float* out);
    /// bvh/node_test.h's bound_packet on one packet of `lanes` rays, its columns in[0 .. 7) (ox, oy,
    /// oz, dx, dy, dz, t_min; `lanes` floats each, 64-byte aligned), the lanes of bit mask `live`, near_row per axis
    /// (0 or 8); the reciprocal directions by safe_inverse. out[0 .. 13) = o_near[3], o_far[3],
    /// inv_lo[3], inv_hi[3], t_min; returns bound_packet's answer.
    bool (*packet_bounds)(const float* const* in, std::uint32_t live, const int* near_row, float* out);
};

/// The probe kernels of `isa` (which must be built; cpu support is the caller's check).
[[nodiscard]] const ProbeKernels& probe_kernels(simd::Isa isa);

}  // namespace rt
