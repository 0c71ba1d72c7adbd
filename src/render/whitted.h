// The recursive Whitted tracer under masks: at width 1 the scalar reference, at width W the packet
// renderer, where lanes go idle as the ray tree diverges (Whitted 1980; Wald et al. 2001 for packets).
#pragma once

#include "render/path.h"
#include "render/stats.h"

namespace rt {
RT_ISA_BEGIN

/// Traces the rays in `active` at `depth`, adds everything they see to `film`, then recurses
/// into the reflected and the refracted branch, each under its own mask. `aov` counts per pixel
/// (render/aov_counters.h) or, as NoCounters, not at all.
template <class Float, class Counters = NoCounters>
void trace_whitted(const SceneData& scene, const PathRay<Float>& rays, int depth, FilmTile& film,
                   RenderCounters& counters, simd::Mask<Float> active, Counters&& aov = Counters()) {
    BounceStats& bounce = counters.at(depth);
    const int live = simd::popcount(active);
    bounce.rays += std::uint64_t(live);
    bounce.lanes_live += std::uint64_t(live);
    bounce.lanes_issued += std::uint64_t(simd::lanes<Float>);

    aov.template trace<Float>(rays.pixel, active, depth);
    const Hit<Float> hit = intersect_closest(scene, rays.ray, active, aov);
    const auto cast_shadow = [&](const ShadowRay<Float>& shadow, simd::Mask<Float> lit) {
        bounce.shadow_rays += std::uint64_t(simd::popcount(lit));
        aov.template shadow<Float>(shadow.pixel, lit);
        const simd::Mask<Float> blocked = occluded(scene, shadow.ray, shadow.t_max, lit, aov);
        deposit(film, shadow.pixel, shadow.contribution, lit && !blocked);
    };
    const Spawned<Float> next = shade(scene, rays, hit, depth, film, cast_shadow, active);
    if (simd::any(next.reflect_active))
        trace_whitted(scene, next.reflect, depth + 1, film, counters, next.reflect_active, aov);
    if (simd::any(next.refract_active))
        trace_whitted(scene, next.refract, depth + 1, film, counters, next.refract_active, aov);
}

RT_ISA_END
}  // namespace rt
