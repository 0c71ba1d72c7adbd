// The Whitted tile renderer (packet mode, and at width 1 the scalar reference): every primary
// packet of the tile traced as a whole ray tree (Whitted 1980; Wald et al. 2001 for packets).
#pragma once

#include "render/primary.h"
#include "render/whitted.h"

namespace rt {
RT_ISA_BEGIN

/// The packet renderer (and, at width 1, the scalar reference) over one tile: every sample of
/// every pixel block, each traced as a whole Whitted tree.
template <class Float, class Counters = NoCounters>
void render_tile_whitted(const SceneData& scene, FilmTile& film, RenderCounters& counters) {
    counters.at(scene.render.max_depth + 1);  // sized once: references into it stay valid
    for_each_primary_packet<Float>(scene, film, [&](const PathRay<Float>& rays, const simd::Mask<Float>& inside) {
        trace_whitted<Float, Counters>(scene, rays, 0, film, counters, inside);
    });
}

RT_ISA_END
}  // namespace rt
