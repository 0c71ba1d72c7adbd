// The kernel table: one per built ISA, each compiled in its own translation unit and namespace.
#pragma once

#include <cstdint>

#include "render/film.h"
#include "render/scene_data.h"
#include "render/stats.h"
#include "simd/isa.h"

namespace rt {

/// Render modes (DESIGN.md): the scalar reference, packets of coherent rays, wavefront queues.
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

/// What one ISA's translation unit provides. All functions are thread-safe.
struct Kernels {
    simd::Isa isa;
    int lanes;
    /// Renders every sample of `film`'s tile (its x0, y0, width, height) into `film.sum`.
    void (*render_tile)(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters);
    /// Closest hit of each ray against every primitive of `scene` (brute force or BVH, as the
    /// renderer does), in packets of `lanes`; lanes where active[i] == 0 are left untouched.
    void (*closest_hits)(const SceneData& scene, const ProbeRays& rays, const std::int32_t* active, ProbeHits hits);
    /// Ray-sphere test of each ray against one sphere (id 0), updating `hits` where closer.
    void (*sphere_hits)(const Float3& center, float radius, const ProbeRays& rays, const std::int32_t* active,
                        ProbeHits hits);
    /// Ray-triangle test of each ray against one triangle (id 0), updating `hits` where closer.
    void (*triangle_hits)(const Float3& a, const Float3& b, const Float3& c, const ProbeRays& rays,
                          const std::int32_t* active, ProbeHits hits);
    /// Element-wise math probes: out[i] = f(x[i], y[i]) for f in exp(x), pow(x, y), schlick(x, y).
    void (*math)(int which, const float* x, const float* y, float* out, int count);
};

/// The kernels of `isa` (which must be built; cpu support is the caller's check).
[[nodiscard]] const Kernels& kernels_for(simd::Isa isa);

}  // namespace rt
