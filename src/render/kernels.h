// The kernel table: one per built ISA, each compiled in its own translation unit and namespace.
#pragma once

#include "render/film.h"
#include "render/scene_data.h"
#include "render/stats.h"
#include "simd/isa.h"

namespace rt {

struct AovTile;  // render/aov.h

/// Render modes (README.md): the scalar reference, packets of coherent rays, wavefront queues.
enum class Mode { scalar, packet, wavefront };

/// What one ISA's translation unit provides: only what the renderer calls (the probe kernels of the
/// tests and benchmarks are built apart, tests/probes/). All functions are thread-safe.
struct Kernels {
    simd::Isa isa;
    int lanes;
    /// Renders every sample of `film`'s tile (its x0, y0, width, height) into `film.sum`.
    void (*render_tile)(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters);
    /// render_tile with per-pixel counters into `aov` (sized to the tile's pixels, render/aov.h).
    void (*render_tile_counted)(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters,
                                AovTile& aov);
};

/// The kernels of `isa` (which must be built; cpu support is the caller's check).
[[nodiscard]] const Kernels& kernels_for(simd::Isa isa);

}  // namespace rt
