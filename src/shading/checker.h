// A 3D checker texture of world position, per lane (the solid texture of FoCG 11.5.1; POV-Ray's checker pigment).
#pragma once

#include "core/math.h"
#include "core/vec3.h"

namespace rt {
RT_ISA_BEGIN

/// Cells past 2^30 of them from the origin are clamped there: every float of that size is an
/// even integer already, so the checker has long stopped alternating (and to_int stays defined).
inline constexpr float checker_cell_limit = 1073741824.f;  // 2^30

/// The checker cell index floor(x / size) along one axis, as an integer. `size` > 0. Lanes
/// whose x is not finite get a clamped index (never undefined behaviour in to_int).
template <class Float>
[[nodiscard]] RT_INLINE simd::Int<Float> checker_cell(const Float& x, const Float& size) {
    // SIMD: min/max with the one NaN rule map NaN to the limit, so the conversion is defined on
    // every lane, live or not; floor_small is exact below 2^31 (and negative values round down).
    const Float q = simd::max(simd::min(x / size, Float(checker_cell_limit)), Float(-checker_cell_limit));
    return simd::to_int(floor_small(q));
}

/// Colour `a` where the cell (i, j, k) = floor(p / size) has i + j + k even, `b` where it is
/// odd (docs/scene-format.md, "Checker textures"). `size` > 0 on every lane.
template <class Float>
[[nodiscard]] RT_INLINE Vec3<Float> checker(const Vec3<Float>& p, const Float& size, const Vec3<Float>& a,
                                         const Vec3<Float>& b) {
    using Int = simd::Int<Float>;
    // SIMD: the parity of i + j + k is the low bit of i ^ j ^ k: no integer add can overflow,
    // and two's complement gives negative cells their parity (-1 is odd).
    const Int parity = (checker_cell(p.x, size) ^ checker_cell(p.y, size) ^ checker_cell(p.z, size)) & Int(1);
    const simd::Mask<Float> even = simd::float_mask<Float>(parity == Int(0));
    return select(even, a, b);
}

RT_ISA_END
}  // namespace rt
