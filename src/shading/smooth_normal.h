// Smooth shading normals: barycentric interpolation of vertex normals (FoCG 2.7.2 barycentrics; Phong 1975), per lane.
#pragma once

#include "core/vec3.h"

namespace rt {
RT_ISA_BEGIN

/// Barycentric coordinates (alpha, beta, gamma) of point `p` in triangle (a, b, c), with
/// p = alpha a + beta b + gamma c for p in the triangle's plane (FoCG 2.7.2):
///   n = (b - a) x (c - a),  alpha = n.((c - b) x (p - b)) / n.n,
///   beta = n.((a - c) x (p - c)) / n.n,  gamma = n.((b - a) x (p - a)) / n.n.
/// A point off the plane (a hit point, to rounding) gets the coordinates of its projection.
template <class Float>
struct Barycentric {
    Float alpha, beta, gamma;
};

template <class Float>
[[nodiscard]] RT_INLINE Barycentric<Float> barycentric(const Vec3<Float>& a, const Vec3<Float>& b,
                                                    const Vec3<Float>& c, const Vec3<Float>& p) {
    const Vec3<Float> n = cross(b - a, c - a);
    // SIMD: one division per lane, then three products (the same at every width).
    const Float inv = Float(1.f) / dot(n, n);
    return {dot(n, cross(c - b, p - b)) * inv, dot(n, cross(a - c, p - c)) * inv, dot(n, cross(b - a, p - a)) * inv};
}

/// normalize(alpha na + beta nb + gamma nc): the interpolated shading normal. Lanes where
/// that sum has no length (opposed vertex normals) come back in `valid` as false.
template <class Float>
[[nodiscard]] RT_INLINE Vec3<Float> interpolate_normal(const Vec3<Float>& na, const Vec3<Float>& nb,
                                                    const Vec3<Float>& nc, const Barycentric<Float>& w,
                                                    simd::Mask<Float>& valid) {
    const Vec3<Float> sum = na * w.alpha + nb * w.beta + nc * w.gamma;
    const Float length2 = dot(sum, sum);
    valid = length2 > Float(0.f);
    return sum / simd::sqrt(simd::select(valid, length2, Float(1.f)));
}

/// The shading normal a hit uses, on the side of the geometric normal `n` (outward; any
/// vertex normal on the other side is flipped to it), given the interpolated normal `ns`.
/// The terminator rule (docs/scene-format.md, "Smooth normals"): where the shading normal,
/// turned to face the incoming ray as the geometric one is, would face away from the viewer
/// (d . ns_f >= 0, possible near silhouettes), the geometric normal is used instead, so
/// shading never lights the back of a surface the ray arrived at from the front.
template <class Float>
[[nodiscard]] RT_INLINE Vec3<Float> shading_normal(const Vec3<Float>& n, const Vec3<Float>& ns,
                                                const simd::Mask<Float>& entering, const Vec3<Float>& d,
                                                simd::Mask<Float> use) {
    const Vec3<Float> out = select(dot(ns, n) < Float(0.f), -ns, ns);
    const Vec3<Float> facing = select(entering, out, -out);  // as n_f = entering ? n : -n
    use = use && dot(facing, d) < Float(0.f);
    return select(use, out, n);
}

RT_ISA_END
}  // namespace rt
