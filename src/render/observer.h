// The Whitted tracer's observer hook: what shade() and trace_whitted() report as they go (docs/vectorization.md, 6).
#pragma once

#include <cstdint>

#include "core/ray.h"
#include "scene/scene.h"

namespace rt {

/// What a film deposit is: the background seen by an escaped ray, a phong hit's ambient term, one
/// light's Blinn-Phong term (after its shadow ray, if any), or a flat-shaded hit's colour.
enum class Term : std::uint8_t { background, ambient, light, flat };

RT_ISA_BEGIN

template <class Float> struct PathRay;
template <class Float> struct ShadowRay;
template <class Float> struct Spawned;

/// The observer every render uses: a type whose static events do nothing. shade() and
/// trace_whitted() take the observer as a template argument only (no object, no argument), so
/// with this default they compile to the same instructions as without the hook. An observer that
/// records (render/explain.cpp, at width 1) keeps its state where its static events can reach it.
/// Events come in the tracer's order; each mask is the lanes the event is about.
struct NullObserver {
    /// A path ray of the tree at `depth` (0: primary) and its closest hit.
    template <class Float>
    static void ray(const PathRay<Float>&, const Hit<Float>&, int /*depth*/, const simd::Mask<Float>&) {}
    /// The surface of the hit: point `p`, geometric normal `n`, material index, whether the ray
    /// enters (d.n < 0), and the ray's weight times Beer's transmittance over its length.
    template <class Float>
    static void surface(const Vec3<Float>& /*p*/, const Vec3<Float>& /*n*/, const simd::Int<Float>& /*material*/,
                        const simd::Mask<Float>& /*entering*/, const Vec3<Float>& /*weight*/,
                        const simd::Mask<Float>&) {}
    /// One light's Blinn-Phong term of a phong hit (`shadow.contribution`), before its shadow ray,
    /// with what it was computed from: the shading normal `n` (facing the viewer), `kd` (the
    /// checker's colour where there is one) and the intensity (an area light's share per sample).
    template <class Float>
    static void light(const Light&, const ShadowRay<Float>&, const Vec3<Float>& /*n*/, const Vec3<Float>& /*kd*/,
                      const Vec3<Float>& /*intensity*/, const simd::Mask<Float>& /*lit*/) {}
    /// The shadow ray's answer: the lanes of `lit` whose segment is blocked.
    template <class Float>
    static void shadow(const ShadowRay<Float>&, const simd::Mask<Float>& /*blocked*/,
                       const simd::Mask<Float>& /*lit*/) {}
    /// A dielectric hit: eta = n_from / n_to, the cosine on the outside, the material's Fresnel
    /// term (Schlick or constant) and the reflected share r used (1 where total internal reflection).
    template <class Float>
    static void dielectric(const Float& /*eta*/, const Float& /*cos_outside*/, const Float& /*fresnel*/,
                           const Float& /*r*/, const simd::Mask<Float>& /*refracts*/, const simd::Mask<Float>&) {}
    /// `color`, a `term`, added to the ray's pixel on the film.
    template <class Float>
    static void deposit(Term, const Vec3<Float>& /*color*/, const simd::Mask<Float>&) {}
    /// The reflect/refract rays the bounce spawned (traced next, reflect first, where active).
    template <class Float>
    static void spawned(const Spawned<Float>&) {}
};

RT_ISA_END
}  // namespace rt
