// Mirror reflection direction r = d - 2 (d.n) n (FoCG 4.8).
#pragma once

#include "core/vec3.h"

namespace rt {
RT_ISA_BEGIN

/// Reflects direction `d` about unit normal `n` (either side). Unit in, unit out (to rounding).
template <class Float>
[[nodiscard]] RT_INLINE Vec3<Float> reflect(const Vec3<Float>& d, const Vec3<Float>& n) {
    const Float two_dn = Float(2.f) * dot(d, n);
    return d - n * two_dn;
}

RT_ISA_END
}  // namespace rt
