// Dielectrics: Snell refraction with total internal reflection, Schlick's Fresnel, Beer's law (FoCG 13.1).
#pragma once

#include "core/math.h"
#include "core/vec3.h"

namespace rt {
RT_ISA_BEGIN

/// Refraction of unit `d` through a surface with unit normal `n` facing the incoming ray
/// (d.n <= 0), eta = n_from / n_to:
///   t = eta (d - n (d.n)) - n sqrt(1 - eta^2 (1 - (d.n)^2)).
/// Returns the lanes that refract; the others undergo total internal reflection (the root's
/// argument is negative) and `t` is left unspecified there.
template <class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> refract(const Vec3<Float>& d, const Vec3<Float>& n, const Float& eta,
                                               Vec3<Float>& t) {
    const Float d_dot_n = dot(d, n);
    const Float k = Float(1.f) - eta * eta * (Float(1.f) - d_dot_n * d_dot_n);
    const simd::Mask<Float> refracts = k >= Float(0.f);
    const Float root = simd::sqrt(simd::max(k, Float(0.f)));
    t = (d - n * d_dot_n) * eta - n * root;
    return refracts;
}

/// Schlick's approximation R = R0 + (1 - R0)(1 - cos)^5 with R0 = ((ior-1)/(ior+1))^2,
/// `cos_theta` measured on the outside of the surface (the vacuum side).
template <class Float>
[[nodiscard]] RT_INLINE Float schlick(const Float& cos_theta, const Float& ior) {
    const Float r = (ior - Float(1.f)) / (ior + Float(1.f));
    const Float r0 = r * r;
    const Float c = Float(1.f) - cos_theta;
    const Float c2 = c * c;
    return r0 + (Float(1.f) - r0) * (c2 * c2 * c);
}

/// Beer's law transmittance exp(-a_i t) per channel over a path of length t in a medium with
/// attenuation a. An infinite t (the ray escaped) gives 0 where a_i > 0 and 1 where a_i = 0.
template <class Float>
[[nodiscard]] RT_INLINE Float beer_channel(const Float& ai, const Float& t) {
    return simd::select(ai > Float(0.f), rt::exp(-(ai * t)), Float(1.f));
}
template <class Float>
[[nodiscard]] RT_INLINE Vec3<Float> beer(const Vec3<Float>& a, const Float& t) {
    return {beer_channel(a.x, t), beer_channel(a.y, t), beer_channel(a.z, t)};
}

RT_ISA_END
}  // namespace rt
