// Rectangular area lights sampled by jittered strata, and spot cones (Cook, Porter, Carpenter 1984; FoCG 13.4.2 soft shadows).
#pragma once

#include <cstdint>

#include "core/rng.h"
#include "core/vec3.h"

namespace rt {
RT_ISA_BEGIN

/// Hash dimensions of the area-light samples: light i uses dimensions (16 + 2i, 17 + 2i);
/// the pixel samplers use 0 and 1, the lens 2 and 3 (core/lens.h).
inline constexpr std::uint32_t area_light_dimension = 16;

/// A hash key for a hit: its point's bits. Every mode, ISA and thread count computes the same
/// float hit point for the same path, so the key (and every sample drawn from it) is the same;
/// different pixels, camera samples and bounces hit different points.
template <class Float>
[[nodiscard]] RT_INLINE simd::UInt<Float> hit_key(const Vec3<Float>& p) {
    using UInt = simd::UInt<Float>;
    const UInt x = simd::as_uint(simd::as_int(p.x)), y = simd::as_uint(simd::as_int(p.y)),
               z = simd::as_uint(simd::as_int(p.z));
    return mix32(mix32(mix32(x) ^ y) ^ z);
}

/// Sample `s` of an area light with `strata` x `strata` strata over its rectangle: stratum
/// (s mod strata, s div strata), one uniform point inside it from the hash of (seed, key, s):
///   corner + edge_u (i + r0) / strata + edge_v (j + r1) / strata.
template <class Float>
[[nodiscard]] RT_INLINE Vec3<Float> area_light_point(const Float3& corner, const Float3& edge_u, const Float3& edge_v,
                                                  int strata, int s, std::uint32_t seed, std::uint32_t light_index,
                                                  const simd::UInt<Float>& key) {
    using UInt = simd::UInt<Float>;
    const std::uint32_t dimension = area_light_dimension + 2 * light_index;
    const Float r0 = unit_float<Float>(hash4(seed, key, UInt(std::uint32_t(s)), dimension));
    const Float r1 = unit_float<Float>(hash4(seed, key, UInt(std::uint32_t(s)), dimension + 1));
    const Float n = Float(float(strata));
    const Float u = (Float(float(s % strata)) + r0) / n, v = (Float(float(s / strata)) + r1) / n;
    return Vec3<Float>(corner) + Vec3<Float>(edge_u) * u + Vec3<Float>(edge_v) * v;
}

/// Lanes inside a spot light's hard cone: the direction from the light to the point,
/// -to_light (unit), within the half-angle of the axis: dot(-to_light, axis) >= cos(angle).
template <class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> in_spot_cone(const Vec3<Float>& to_light, const Float3& axis, float cos_angle) {
    return dot(-to_light, Vec3<Float>(axis)) >= Float(cos_angle);
}

RT_ISA_END
}  // namespace rt
