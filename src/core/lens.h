// Thin-lens camera rays for depth of field (Cook, Porter, Carpenter 1984; FoCG 13.4.4; Shirley and Chiu 1997 concentric disc).
#pragma once

#include <cstdint>

#include "core/camera.h"

namespace rt {
RT_ISA_BEGIN

/// Hash dimensions of the lens sample (the pixel samplers use 0 and 1).
inline constexpr std::uint32_t lens_dimension = 2;

/// sin x and cos x for |x| <= pi/4, Cephes sinf/cosf polynomials (S. Moshier), written once
/// over the lane type so every width rounds alike.
template <class Float>
RT_INLINE void sin_cos_quarter(const Float& x, Float& s, Float& c) {
    const Float z = x * x;
    s = x + x * z * ((Float(-1.9515295891e-4f) * z + Float(8.3321608736e-3f)) * z - Float(1.6666654611e-1f));
    c = Float(1.f) - Float(0.5f) * z +
        z * z * ((Float(2.443315711809948e-5f) * z - Float(1.388731625493765e-3f)) * z + Float(4.166664568298827e-2f));
}

/// A point (x, y) of the unit disc from (u, v) in [0,1)^2 by Shirley and Chiu's concentric
/// mapping: the square [-1,1]^2 as rings, uniform in area, neighbouring (u, v) staying neighbours.
template <class Float>
RT_INLINE void concentric_disc(const Float& u, const Float& v, Float& x, Float& y) {
    const Float zero(0.f), quarter_pi(0.785398163397448f);
    const Float a = Float(2.f) * u - Float(1.f), b = Float(2.f) * v - Float(1.f);
    const simd::Mask<Float> wide = simd::abs(a) > simd::abs(b);  // the left and right wedges
    const Float r = simd::select(wide, a, b);
    // SIMD: both wedges' angles, each with a divisor that is never 0, then one select.
    const Float num = simd::select(wide, b, a);
    const Float den = simd::select(r == zero, Float(1.f), r);
    Float s, c;
    sin_cos_quarter(quarter_pi * (num / den), s, c);
    // wide: phi = pi/4 b/a, (cos phi, sin phi); else phi = pi/2 - pi/4 a/b, (sin, cos).
    x = r * simd::select(wide, c, s);
    y = r * simd::select(wide, s, c);
}

/// The thin-lens ray of the pinhole ray `pinhole` (from the eye, unit direction) for sample
/// `sample` of pixel `pixel`: it starts at a point of the lens disc (diameter cam.aperture,
/// centred on the eye, in the plane of right and up) and passes through the point where the
/// pinhole ray meets the plane of focus (perpendicular to forward, at cam.focus_distance), so
/// points on that plane stay sharp and others blur to a disc (docs/scene-format.md, "Depth of field").
template <class Float>
[[nodiscard]] inline Ray<Float> lens_ray(const CameraFrame& cam, const Ray<Float>& pinhole,
                                         const simd::UInt<Float>& pixel, const simd::UInt<Float>& sample,
                                         std::uint32_t seed) {
    using V = Vec3<Float>;
    const Float t = Float(cam.focus_distance) / dot(pinhole.dir, V(cam.forward));
    const V focus = pinhole.org + pinhole.dir * t;
    Float x, y;
    concentric_disc(unit_float<Float>(hash4(seed, pixel, sample, lens_dimension)),
                    unit_float<Float>(hash4(seed, pixel, sample, lens_dimension + 1)), x, y);
    const Float radius(0.5f * cam.aperture);
    Ray<Float> ray;
    ray.org = V(cam.eye) + V(cam.right) * (x * radius) + V(cam.up) * (y * radius);
    ray.dir = normalize(focus - ray.org);
    ray.t_min = Float(0.f);
    return ray;
}

RT_ISA_END
}  // namespace rt
