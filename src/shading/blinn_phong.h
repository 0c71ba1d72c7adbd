// Blinn-Phong reflection for one light, per lane (FoCG 4.5.2, with Blinn's half vector).
#pragma once

#include "core/math.h"
#include "core/vec3.h"

namespace rt {
RT_ISA_BEGIN

/// One light's Blinn-Phong term kd I max(0, n.l) + ks I max(0, n.h)^p, with h = normalize(l + v)
/// and v = -d the direction to the viewer. `n` faces the viewer, `l` points to the light; both
/// unit. Lanes where n.l <= 0 get zero (the light is behind the surface).
template <class Float>
[[nodiscard]] RT_INLINE Vec3<Float> blinn_phong(const Vec3<Float>& n, const Vec3<Float>& l, const Vec3<Float>& d,
                                             const Vec3<Float>& kd, const Vec3<Float>& ks, const Float& shininess,
                                             const Vec3<Float>& intensity) {
    const Float n_dot_l = dot(n, l);
    const Vec3<Float> h = normalize(l - d);
    const Float n_dot_h = simd::max(dot(n, h), Float(0.f));
    const Float specular = rt::pow(n_dot_h, shininess);
    const Vec3<Float> term = kd * intensity * n_dot_l + ks * intensity * specular;
    const simd::Mask<Float> lit = n_dot_l > Float(0.f);
    return select(lit, term, Vec3<Float>(Float(0.f), Float(0.f), Float(0.f)));
}

RT_ISA_END
}  // namespace rt
