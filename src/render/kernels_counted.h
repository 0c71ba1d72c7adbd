// The renderers with AOV counters: included by exactly one translation unit per ISA (isa_*_aov.cpp,
// kernels_scalar_aov.cpp), apart from the product's kernels so that their code stays the same.
#pragma once

#include "render/aov_counters.h"
#include "render/kernels.h"
#include "render/tile.h"
#include "render/wavefront.h"

namespace rt {
RT_ISA_BEGIN

/// The body of render_tile_counted (kernels_impl.h) at lane type `Float`.
template <class Float>
void render_tile_counted_at(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters,
                            AovTile& aov) {
    PixelCounters::tile = &aov;
    PixelCounters::current = 0;
    if (mode == Mode::wavefront) {
        render_tile_wavefront<Float, PixelCounters>(scene, film, counters);
    } else {
        render_tile_whitted<Float, PixelCounters>(scene, film, counters);
    }
    PixelCounters::tile = nullptr;
}

void render_tile_counted(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters, AovTile& aov);

RT_ISA_END
}  // namespace rt
