// The body of every ISA's kernel table: included by exactly one translation unit per ISA.
#pragma once

#include "render/kernels.h"
#include "render/tile.h"
#include "render/wavefront.h"

namespace rt {
RT_ISA_BEGIN

template <class Float>
void render_tile(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters) {
    if (mode == Mode::wavefront) {
        render_tile_wavefront<Float>(scene, film, counters);
    } else {
        render_tile_whitted<Float>(scene, film, counters);
    }
}

/// render_tile with AOV counters, compiled in its own translation unit per ISA (kernels_counted.h).
// SIMD: sharing this translation unit would change GCC's inlining of the product's code.
void render_tile_counted(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters, AovTile& aov);

/// The table for lane type `Float`. constexpr, and the tables `constinit`: a table built at
/// start-up would run code compiled for its ISA before main, and an AVX-512 table initialiser
/// is SIGILL on a CPU without AVX-512.
template <class Float>
[[nodiscard]] constexpr Kernels make_kernels(simd::Isa isa) {
    return Kernels{isa, simd::lanes<Float>, &render_tile<Float>, &render_tile_counted};
}

RT_ISA_END
}  // namespace rt
