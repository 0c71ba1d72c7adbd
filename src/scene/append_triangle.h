// Appending a triangle to the SoA Triangles with its unit geometric normal n = normalize((b-a) x (c-a)) (FoCG 4.4.2).
#pragma once

#include <cstdint>

#include "core/float3.h"
#include "scene/scene.h"

namespace rt {

/// Whether a triangle has a usable normal.
enum class TriangleShape : std::uint8_t {
    ok,
    zero_area,   ///< (b-a) x (c-a) is zero in float: collinear or coincident vertices
    not_finite,  ///< the normal overflows 32-bit floats (coordinates far too large)
};

/// The unit normal of triangle (a, b, c), computed in float as every renderer expects it:
/// e1 = b-a, e2 = c-a, n = (e1.y*e2.z - e1.z*e2.y, e1.z*e2.x - e1.x*e2.z, e1.x*e2.y - e1.y*e2.x),
/// then each component divided by sqrtf(n.x*n.x + n.y*n.y + n.z*n.z). `n` is set only when ok.
[[nodiscard]] TriangleShape triangle_normal(const Float3& a, const Float3& b, const Float3& c, Float3& n);

/// Appends (a, b, c, its normal, material) to `triangles` when its shape is ok; otherwise
/// appends nothing and returns why.
[[nodiscard]] TriangleShape append_triangle(Triangles& triangles, const Float3& a, const Float3& b,
                                            const Float3& c, std::uint32_t material);

}  // namespace rt
