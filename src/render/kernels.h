// The kernel table: one per built ISA, each compiled in its own translation unit and namespace.
#pragma once

#include <cstdint>

#include "render/film.h"
#include "render/scene_data.h"
#include "render/stats.h"
#include "simd/isa.h"

namespace rt {

struct AovTile;  // render/aov.h

/// Render modes (README.md): the scalar reference, packets of coherent rays, wavefront queues.
enum class Mode { scalar, packet, wavefront };

/// Rays in SoA form for the probe entry points used by tests and benchmarks; every array
/// holds `count` values, padded to a multiple of 16 and 64-byte aligned.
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
};

/// The fixed camera of Probe::camera_ray: eye (0,0,5) looking at the origin, fov_y 60, 64x48.
[[nodiscard]] CameraFrame probe_camera();

/// What one ISA's translation unit provides. All functions are thread-safe.
struct Kernels {
    simd::Isa isa;
    int lanes;
    /// Renders every sample of `film`'s tile (its x0, y0, width, height) into `film.sum`.
    void (*render_tile)(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters);
    /// render_tile with per-pixel counters into `aov` (sized to the tile's pixels, render/aov.h).
    void (*render_tile_counted)(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters,
                                AovTile& aov);
    /// Closest hit of each ray against every primitive of `scene` (brute force or BVH, as the
    /// renderer does), in packets of `lanes`; lanes where active[i] == 0 are left untouched.
    void (*closest_hits)(const SceneData& scene, const ProbeRays& rays, const std::int32_t* active, ProbeHits hits);
    /// Any hit of each ray within (0, t_max[i]) through the scene's BVH: occluded[i] = 1 or 0,
    /// for lanes where active[i] != 0 (others untouched).
    void (*any_hits)(const SceneData& scene, const ProbeRays& rays, const float* t_max, const std::int32_t* active,
                     std::int32_t* occluded);
    /// Ray-sphere test of each ray against one sphere (id 0), updating `hits` where closer.
    void (*sphere_hits)(const Float3& center, float radius, const ProbeRays& rays, const std::int32_t* active,
                        ProbeHits hits);
    /// Ray-triangle test of each ray against one triangle (id 0), updating `hits` where closer.
    void (*triangle_hits)(const Float3& a, const Float3& b, const Float3& c, const ProbeRays& rays,
                          const std::int32_t* active, ProbeHits hits);
    /// Each ray against every sphere / triangle of a list (ids = list index), the hit record kept
    /// in registers across the list as in a BVH leaf: the kernels' own throughput.
    void (*sphere_list_hits)(const Spheres& spheres, const ProbeRays& rays, const std::int32_t* active, ProbeHits hits);
    void (*triangle_list_hits)(const Triangles& triangles, const ProbeRays& rays, const std::int32_t* active,
                               ProbeHits hits);
    /// Runs one lane kernel element-wise over SoA columns (see Probe for each layout), in
    /// packets with the last one partial; outputs of lanes where active[i] == 0 are not written.
    void (*probe)(Probe kernel, const float* const* in, float* const* out, const std::int32_t* active, int count);
    /// Compaction probe: writes the lanes of in[0 .. lanes) selected by bit mask `keep` to `out`,
    /// in order, through simd::compress_store; returns the count (also checks bitmask/popcount).
    int (*compact)(const float* in, std::uint32_t keep, float* out);
};

/// The kernels of `isa` (which must be built; cpu support is the caller's check).
[[nodiscard]] const Kernels& kernels_for(simd::Isa isa);

}  // namespace rt
