// Ray-triangle intersection by Cramer's rule on the barycentric system (FoCG 4.4.2), one ray per lane.
#pragma once

#include "core/ray.h"

namespace rt {
RT_ISA_BEGIN

/// A triangle's vertices a, b, c, broadcast to every lane.
struct TriangleData {
    Float3 a, b, c;
};

/// Solves e + t d = a + beta (b - a) + gamma (c - a) as the 3x3 system
///   [a-b  a-c  d] [beta gamma t]^T = a - e
/// by Cramer's rule, with FoCG's names a..l for the matrix entries. The hit is inside when
/// beta >= 0, gamma >= 0, beta + gamma <= 1: edges belong to the triangle (DESIGN.md), so
/// neighbours sharing an edge don't leave a crack between them. A ray parallel to the plane
/// has M = 0 and misses.
template <class Float>
struct Cramer {
    Float beta, gamma, t;
    simd::Mask<Float> valid;
};

template <class Float>
[[nodiscard]] inline Cramer<Float> solve_cramer(const TriangleData& tri, const Ray<Float>& ray) {
    const Float a = Float(tri.a.x - tri.b.x), b = Float(tri.a.y - tri.b.y), c = Float(tri.a.z - tri.b.z);
    const Float d = Float(tri.a.x - tri.c.x), e = Float(tri.a.y - tri.c.y), f = Float(tri.a.z - tri.c.z);
    const Float g = ray.dir.x, h = ray.dir.y, i = ray.dir.z;
    const Float j = Float(tri.a.x) - ray.org.x, k = Float(tri.a.y) - ray.org.y, l = Float(tri.a.z) - ray.org.z;
    const Float ei_hf = e * i - h * f, gf_di = g * f - d * i, dh_eg = d * h - e * g;
    const Float ak_jb = a * k - j * b, jc_al = j * c - a * l, bl_kc = b * l - k * c;
    const Float m = a * ei_hf + b * gf_di + c * dh_eg;
    // SIMD: one division for all three unknowns, and only after the cheap tests below.
    const Float inv_m = Float(1.f) / m;
    Cramer<Float> out;
    out.beta = (j * ei_hf + k * gf_di + l * dh_eg) * inv_m;
    out.gamma = (i * ak_jb + h * jc_al + g * bl_kc) * inv_m;
    out.t = -(f * ak_jb + e * jc_al + d * bl_kc) * inv_m;
    out.valid = (m != Float(0.f)) && out.beta >= Float(0.f) && out.gamma >= Float(0.f) &&
                (out.beta + out.gamma) <= Float(1.f);
    return out;
}

/// Nearest hit with triangle `tri` (id `prim`); updates lanes in `active` that hit it closer
/// than `hit` within (t_min, hit.t); returns those lanes.
template <class Float>
[[nodiscard]] inline simd::Mask<Float> intersect(const TriangleData& tri, std::int32_t prim, const Ray<Float>& ray,
                                                 Hit<Float>& hit, simd::Mask<Float> active) {
    const Cramer<Float> s = solve_cramer(tri, ray);
    active = active && s.valid && s.t > ray.t_min && closer(hit, s.t, prim);
    hit.t = simd::select(active, s.t, hit.t);
    hit.prim = simd::select(active, simd::Int<Float>(prim), hit.prim);
    return active;
}

/// Any hit in (t_min, t_max) for lanes in `active`.
template <class Float>
[[nodiscard]] inline simd::Mask<Float> occludes(const TriangleData& tri, const Ray<Float>& ray, const Float& t_max,
                                                simd::Mask<Float> active) {
    const Cramer<Float> s = solve_cramer(tri, ray);
    return active && s.valid && s.t > ray.t_min && s.t < t_max;
}

RT_ISA_END
}  // namespace rt
