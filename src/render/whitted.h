// The recursive Whitted tracer under masks: at width 1 the scalar reference, at width W the packet
// renderer, where lanes go idle as the ray tree diverges (Whitted 1980; Wald et al. 2001 for packets).
#pragma once

#include "render/path.h"
#include "render/stats.h"

namespace rt {
RT_ISA_BEGIN

/// Packet mode's shadow rays: the lit lanes of each shadow packet traced at once (any hit), the
/// unblocked ones added to the film, and counted in `bounce`. One named type, so that every
/// caller that shades this way (trace_whitted, and the camera packets of both modes in
/// render/camera_bounce.h) runs one instantiation of shade().
template <class Float, class Counters = NoCounters, class Observer = NullObserver>
struct ShadowsAtOnce {
    const SceneData& scene;
    FilmTile& film;
    BounceStats& bounce;
    RT_INLINE void operator()(const ShadowRay<Float>& shadow, simd::Mask<Float> lit) const {
        bounce.shadow_rays += std::uint64_t(simd::popcount(lit));
        if constexpr (counting<Counters>) Counters::template shadow<Float>(shadow.pixel, lit);
        const simd::Mask<Float> blocked = occluded<Float, Counters>(scene, shadow.ray, shadow.t_max, lit);
        Observer::shadow(shadow, blocked, lit);
        add_term<Observer>(film, Term::light, shadow.pixel, shadow.contribution, lit && !blocked);
    }
};

/// Traces the rays in `active` at `depth`, adds everything they see to `film`, then recurses
/// into the reflected and the refracted branch, each under its own mask. `Counters` count per
/// pixel (render/aov_counters.h) or, as NoCounters, not at all. `Observer` hears each ray, hit,
/// term and deposit (render/observer.h); the default hears nothing.
template <class Float, class Counters = NoCounters, class Observer = NullObserver>
void trace_whitted(const SceneData& scene, const PathRay<Float>& rays, int depth, FilmTile& film,
                   RenderCounters& counters, simd::Mask<Float> active) {
    BounceStats& bounce = counters.at(depth);
    const int live = simd::popcount(active);
    bounce.rays += std::uint64_t(live);
    bounce.lanes_live += std::uint64_t(live);
    bounce.lanes_issued += std::uint64_t(simd::lanes<Float>);

    if constexpr (counting<Counters>) Counters::template trace<Float>(rays.pixel, active, depth);
    const Hit<Float> hit = intersect_closest<Float, Counters>(scene, rays.ray, active);
    Observer::ray(rays, hit, depth, active);
    const Spawned<Float> next =
        shade<Observer>(scene, rays, hit, depth, film, ShadowsAtOnce<Float, Counters, Observer>{scene, film, bounce}, active);
    Observer::spawned(next);
    // SIMD: each branch is traced under its own mask, so lanes whose ray does not take it sit
    // idle down the whole subtree: what the wavefront's compaction (render/wavefront.h) avoids.
    if (simd::any(next.reflect_active))
        trace_whitted<Float, Counters, Observer>(scene, next.reflect, depth + 1, film, counters, next.reflect_active);
    if (simd::any(next.refract_active))
        trace_whitted<Float, Counters, Observer>(scene, next.refract, depth + 1, film, counters, next.refract_active);
}

RT_ISA_END
}  // namespace rt
