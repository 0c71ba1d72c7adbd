// Ray-triangle intersection: Cramer's rule on the barycentric system as the assignment derives it
// (FoCG 4.4.2), and the watertight test the renderer uses (Woop et al. 2013), rays in lanes against
// one broadcast triangle and one ray against a leaf group of triangles in lanes (the triangle
// kind's tests; its data: geometry/triangles.h).
#pragma once

#include <limits>
#include <utility>

#include "geometry/kind_tests.h"
#include "geometry/triangles.h"

namespace rt {
RT_ISA_BEGIN

/// A triangle's vertices a, b, c, broadcast to every lane.
struct TriangleData {
    Float3 a, b, c;
};

/// Solves e + t d = a + beta (b - a) + gamma (c - a) as the 3x3 system
///   [a-b  a-c  d] [beta gamma t]^T = a - e
/// by Cramer's rule, with FoCG's names a..l for the matrix entries. The hit is inside when
/// beta >= 0, gamma >= 0, beta + gamma <= 1: edges belong to the triangle (docs/scene-format.md, "Intersections and normals"), so
/// neighbours sharing an edge don't leave a crack between them. A ray parallel to the plane
/// has M = 0 and misses.
template <class Float>
struct Cramer {
    Float beta, gamma, t;
    simd::Mask<Float> valid;
};

/// The assignment's derivation, kept as the reference for the known-answer tests: in floating
/// point two triangles sharing an edge compute beta and gamma differently, so a ray through the
/// edge can miss both (a crack). The renderer therefore uses `solve_watertight` below, which
/// agrees with Cramer's rule on t and on which side of each edge a point lies, except within
/// rounding of an edge, where it is consistent between neighbours.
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

/// A ray prepared for the watertight test (Woop, Benthin, Wald 2013, "Watertight ray/triangle
/// intersection", JCGT 2(1)): per lane, the axes permuted so that the direction's largest
/// component is z (kx, ky, kz), and the shear that makes the ray the +z axis.
template <class Float>
struct TriangleRay {
    Vec3<Float> org;
    Float t_min;
    simd::Mask<Float> kz_is_x, kz_is_y, swap;  ///< kz == x / y (else z); swap kx, ky (d[kz] < 0)
    Float sx, sy, sz;
    /// Every lane has the same permutation (kx, ky, kz), the common case for coherent packets.
    /// SIMD: then vertices are permuted by index, not per lane by selects; `org_k` is org permuted.
    bool uniform = false;
    int kx = 0, ky = 1, kz = 2;
    Vec3<Float> org_k;
};

/// (v[kx], v[ky], v[kz]) per lane.
template <class Float>
[[nodiscard]] RT_INLINE Vec3<Float> permute(const TriangleRay<Float>& r, const Vec3<Float>& v) {
    // kz = x: kx = y, ky = z;  kz = y: kx = z, ky = x;  kz = z: kx = x, ky = y.
    const Float kz = simd::select(r.kz_is_x, v.x, simd::select(r.kz_is_y, v.y, v.z));
    const Float kx = simd::select(r.kz_is_x, v.y, simd::select(r.kz_is_y, v.z, v.x));
    const Float ky = simd::select(r.kz_is_x, v.z, simd::select(r.kz_is_y, v.x, v.y));
    return {simd::select(r.swap, ky, kx), simd::select(r.swap, kx, ky), kz};
}

template <class Float>
[[nodiscard]] RT_INLINE TriangleRay<Float> prepare_triangle_ray(const Ray<Float>& ray) {
    TriangleRay<Float> r;
    r.org = ray.org;
    r.t_min = ray.t_min;
    const Float ax = simd::abs(ray.dir.x), ay = simd::abs(ray.dir.y), az = simd::abs(ray.dir.z);
    r.kz_is_x = ax > ay && ax > az;
    r.kz_is_y = !r.kz_is_x && ay > az;
    r.swap = simd::Mask<Float>(false);
    const Float dz = permute(r, ray.dir).z;
    r.swap = dz < Float(0.f);  // keeps the winding: the sign of U, V, W stays meaningful
    const Vec3<Float> d = permute(r, ray.dir);
    r.sx = d.x / d.z;
    r.sy = d.y / d.z;
    r.sz = Float(1.f) / d.z;
    const auto same = [](const simd::Mask<Float>& m) {
        const std::uint32_t bits = simd::bitmask(m);
        return bits == 0 || bits == simd::bitmask(simd::Mask<Float>(true));
    };
    r.uniform = same(r.kz_is_x) && same(r.kz_is_y) && same(r.swap);
    if (r.uniform) {
        r.kz = simd::any(r.kz_is_x) ? 0 : simd::any(r.kz_is_y) ? 1 : 2;
        r.kx = (r.kz + 1) % 3;
        r.ky = (r.kx + 1) % 3;
        if (simd::any(r.swap)) std::swap(r.kx, r.ky);
        r.org_k = permute(r, r.org);
    }
    return r;
}

/// The watertight test: the triangle's vertices relative to the origin, sheared into ray space,
/// give 2D edge functions U, V, W; a point on an edge shared by two triangles gets the same edge
/// value (up to sign) from both, so it is never rejected by both. Edges inclusive (docs/scene-format.md).
/// Solves for t by barycentric interpolation of the sheared z (the division only at the end).
template <class Float>
using Watertight = LaneHits<Float>;

/// The sheared vertices (ax, ay, bx, by, cx, cy) and edge functions (u, v, w) of a packet, as
/// floats in memory: what the double-precision fallback reads and rewrites.
template <class Float>
struct ShearedEdges {
    alignas(64) float s[6][simd::lanes<Float>];
    alignas(64) float e[3][simd::lanes<Float>];
};

/// U, V, W (e[0..2]) of the lanes in `lanes` recomputed from the sheared vertices in double
/// precision (products of floats are exact in double, so the sign is right), then rounded back
/// to float.
template <class Float>
[[gnu::noinline]] void recompute_edges_in_double(const simd::Mask<Float>& lanes, ShearedEdges<Float>& x) {
    simd::for_each_lane(lanes, [&](int k) {
        const double dax = x.s[0][k], day = x.s[1][k], dbx = x.s[2][k], dby = x.s[3][k], dcx = x.s[4][k],
                     dcy = x.s[5][k];
        x.e[0][k] = float(dcx * dby - dcy * dbx);
        x.e[1][k] = float(dax * dcy - day * dcx);
        x.e[2][k] = float(dbx * day - dby * dax);
    });
}

/// The test proper, on vertices already relative to the origin and permuted to (kx, ky, kz),
/// with the shear (sx, sy, sz). Lanes outside `live` are never recomputed in double. Rays in
/// lanes (solve_watertight below) and triangles in lanes (the BVH's leaf groups) both call
/// this, so a ray and a triangle give the same bits whichever is in the lanes.
///
/// Two stages (watertight_stage, then watertight_finish): list scans run the first stage of the
/// next triangles while the division of earlier ones is in flight (geometry/list_scan.h).
template <class Float>
struct WatertightStage {
    Float t_scaled, det;      ///< t = t_scaled / det
    simd::Mask<Float> valid;  ///< inside the edges, and det != 0
};

/// The first stage into `t_scaled` and `det`, returning `valid`. SIMD: the values by reference,
/// not a WatertightStage: GCC kept the returned struct in memory, two vector stores per triangle
/// that nothing read (64 bytes each at AVX-512; docs/benchmarks.md, "Primitive kernels, session 7",
/// the kern2 section). The struct forms below call this one.
template <class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> watertight_stage(const Vec3<Float>& a, const Vec3<Float>& b,
                                                        const Vec3<Float>& c, const Float& sx, const Float& sy,
                                                        const Float& sz, const simd::Mask<Float>& live,
                                                        Float& t_scaled, Float& det) {
    const Float ax = a.x - sx * a.z, ay = a.y - sy * a.z;
    const Float bx = b.x - sx * b.z, by = b.y - sy * b.z;
    const Float cx = c.x - sx * c.z, cy = c.y - sy * c.z;
    Float u = cx * by - cy * bx;
    Float v = ax * cy - ay * cx;
    Float w = bx * ay - by * ax;
    const Float zero(0.f);
    // An edge function that rounds to exactly 0 may have the wrong sign: recompute those lanes
    // in double, as the paper does (rare: rays through edges and vertices, or edge-on slivers).
    // SIMD: one product filters first. u v w is 0 or NaN in every lane where one of them is 0
    // (0 times a finite value is 0, times inf or NaN it is NaN, and NaN stays NaN), and
    // otherwise only where it underflows or one of them is NaN; only then are the three
    // compared. One multiply-compare instead of three compares, their masks' or and the mask
    // kept for the call on every triangle's path (docs/benchmarks.md, "Primitive kernels, session 7").
    if (simd::any(live && simd::zero_or_nan(u * v * w))) [[unlikely]] {
        const simd::Mask<Float> exact_zero = live && (u == zero || v == zero || w == zero);
        if (simd::any(exact_zero)) {
            // SIMD: the values go to memory here, on this rare path, not before the test: a
            // function taking them by reference would keep all nine in memory, nine vector
            // stores per triangle on the common path.
            ShearedEdges<Float> x;
            simd::store<Float>(x.s[0], ax); simd::store<Float>(x.s[1], ay); simd::store<Float>(x.s[2], bx);
            simd::store<Float>(x.s[3], by); simd::store<Float>(x.s[4], cx); simd::store<Float>(x.s[5], cy);
            simd::store<Float>(x.e[0], u); simd::store<Float>(x.e[1], v); simd::store<Float>(x.e[2], w);
            recompute_edges_in_double(exact_zero, x);
            u = simd::load<Float>(x.e[0]);
            v = simd::load<Float>(x.e[1]);
            w = simd::load<Float>(x.e[2]);
        }
    }
    const simd::Mask<Float> inside = (u >= zero && v >= zero && w >= zero) || (u <= zero && v <= zero && w <= zero);
    det = u + v + w;
    t_scaled = u * (sz * a.z) + v * (sz * b.z) + w * (sz * c.z);
    return inside && det != zero;
}

template <class Float>
[[nodiscard]] RT_INLINE WatertightStage<Float> watertight_stage(const Vec3<Float>& a, const Vec3<Float>& b,
                                                             const Vec3<Float>& c, const Float& sx, const Float& sy,
                                                             const Float& sz, const simd::Mask<Float>& live) {
    WatertightStage<Float> s;
    s.valid = watertight_stage(a, b, c, sx, sy, sz, live, s.t_scaled, s.det);
    return s;
}

template <class Float>
[[nodiscard]] RT_INLINE Watertight<Float> watertight_finish(const WatertightStage<Float>& s) {
    Watertight<Float> out;
    out.valid = s.valid;
    out.t = s.t_scaled / s.det;
    return out;
}

template <class Float>
[[nodiscard]] RT_INLINE Watertight<Float> watertight_sheared(const Vec3<Float>& a, const Vec3<Float>& b,
                                                          const Vec3<Float>& c, const Float& sx, const Float& sy,
                                                          const Float& sz, const simd::Mask<Float>& live) {
    Float t_scaled, det;  // not a WatertightStage: see watertight_stage
    Watertight<Float> out;
    out.valid = watertight_stage(a, b, c, sx, sy, sz, live, t_scaled, det);
    out.t = t_scaled / det;
    return out;
}

/// An axis permutation (kx, ky, kz) known at compile time.
template <int Kx, int Ky, int Kz>
struct Axes {
    static constexpr int kx = Kx, ky = Ky, kz = Kz;
};

/// Coordinate `k` (0 x, 1 y, 2 z) of `v`, `k` known at compile time.
template <int k>
[[nodiscard]] RT_INLINE float coord(const Float3& v) {
    if constexpr (k == 0) return v.x;
    else if constexpr (k == 1) return v.y;
    else return v.z;
}

/// Calls `f(Axes<kx, ky, kz>{})` with the uniform permutation of `r` (one of six; r.uniform
/// must hold). SIMD: each case then reads a triangle's coordinates by compile-time index,
/// straight from where they are, not through a copy on the stack indexed by r.kx (a store and
/// a reload at the head of every triangle's chain: docs/benchmarks.md, "Primitive kernels, kern
/// session 5"); the branch is the same for every triangle of a packet, so it is predicted.
template <class Float, class F>
RT_INLINE decltype(auto) with_axes(const TriangleRay<Float>& r, F&& f) {
    switch (r.kz * 3 + r.kx) {
        case 0 * 3 + 1: return f(Axes<1, 2, 0>{});
        case 0 * 3 + 2: return f(Axes<2, 1, 0>{});
        case 1 * 3 + 2: return f(Axes<2, 0, 1>{});
        case 1 * 3 + 0: return f(Axes<0, 2, 1>{});
        case 2 * 3 + 1: return f(Axes<1, 0, 2>{});
        default: return f(Axes<0, 1, 2>{});
    }
}

/// A packet whose lanes share the permutation `A` (TriangleRay::uniform), `A` known at compile
/// time: a list scan chooses it once per list (KindTests<TriangleKind>::scan), not per triangle.
/// `neg_org` is -org_k, negated once per list.
/// (Only at 16 lanes: at AVX2 the member alone, unused, cost 2 instructions per triangle in the scan.)
template <class A, class Float, bool negated = (simd::lanes<Float> == 16)>
struct AxesRay {
    const TriangleRay<Float>& ray;
    Vec3<Float> neg_org;
};
template <class A, class Float>
struct AxesRay<A, Float, false> {
    const TriangleRay<Float>& ray;
};

template <class A, class Float>
[[nodiscard]] RT_INLINE AxesRay<A, Float> axes_ray(const TriangleRay<Float>& r) {
    if constexpr (simd::lanes<Float> == 16) return {r, Vec3<Float>{-r.org_k.x, -r.org_k.y, -r.org_k.z}};
    else return {r};
}

/// The first stage of the watertight test of `tri` against a packet whose lanes share the
/// permutation `A` (r.uniform): `tri`'s coordinates chosen at compile time, the same values as
/// the selects of `permute` give. SIMD: at AVX-512, v - org computed as v + (-org), which IEEE
/// 754 defines it to be (the same bits, signed zeros included), so that the broadcast vertex
/// coordinate is the second operand of a commutative add: one `vaddps` with an embedded broadcast
/// from memory ({1to16}) instead of a `vbroadcastss` and a `vsubps`, nine instructions fewer per
/// triangle (docs/benchmarks.md, "Primitive kernels, session 8, round 2").
template <class A, class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> watertight_stage_axes(const TriangleData& tri, const AxesRay<A, Float>& r,
                                                             const simd::Mask<Float>& live, Float& t_scaled,
                                                             Float& det) {
    const auto rel = [&](const Float3& v) RT_INLINE_LAMBDA {
        if constexpr (simd::lanes<Float> == 16)
            return Vec3<Float>{r.neg_org.x + Float(coord<A::kx>(v)), r.neg_org.y + Float(coord<A::ky>(v)),
                               r.neg_org.z + Float(coord<A::kz>(v))};
        else  // no embedded broadcast: three more live vectors only cost registers (AVX2 spilled them)
            return Vec3<Float>{Float(coord<A::kx>(v)) - r.ray.org_k.x, Float(coord<A::ky>(v)) - r.ray.org_k.y,
                               Float(coord<A::kz>(v)) - r.ray.org_k.z};
    };
    return watertight_stage(rel(tri.a), rel(tri.b), rel(tri.c), r.ray.sx, r.ray.sy, r.ray.sz, live, t_scaled, det);
}

template <class A, class Float>
[[nodiscard]] RT_INLINE WatertightStage<Float> watertight_stage_axes(const TriangleData& tri,
                                                                  const AxesRay<A, Float>& r,
                                                                  const simd::Mask<Float>& live) {
    WatertightStage<Float> s;
    s.valid = watertight_stage_axes<A>(tri, r, live, s.t_scaled, s.det);
    return s;
}

/// The first stage of the watertight test of `tri` against the packet `r` (watertight_stage).
template <class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> solve_watertight_stage(const TriangleData& tri, const TriangleRay<Float>& r,
                                                              const simd::Mask<Float>& live, Float& t_scaled,
                                                              Float& det) {
    if (r.uniform) {
        // SIMD: only the nine vertex coordinates are chosen per case; the test itself is one
        // copy after the switch (six copies would be six times the code in every leaf loop).
        Vec3<Float> a, b, c;
        with_axes(r, [&](auto axes) RT_INLINE_LAMBDA {
            using A = decltype(axes);
            const auto rel = [&](const Float3& v) RT_INLINE_LAMBDA {
                return Vec3<Float>{Float(coord<A::kx>(v)) - r.org_k.x, Float(coord<A::ky>(v)) - r.org_k.y,
                                   Float(coord<A::kz>(v)) - r.org_k.z};
            };
            a = rel(tri.a);
            b = rel(tri.b);
            c = rel(tri.c);
        });
        return watertight_stage(a, b, c, r.sx, r.sy, r.sz, live, t_scaled, det);
    }
    const Vec3<Float> a = permute(r, Vec3<Float>(tri.a) - r.org);
    const Vec3<Float> b = permute(r, Vec3<Float>(tri.b) - r.org);
    const Vec3<Float> c = permute(r, Vec3<Float>(tri.c) - r.org);
    return watertight_stage(a, b, c, r.sx, r.sy, r.sz, live, t_scaled, det);
}

template <class Float>
[[nodiscard]] RT_INLINE WatertightStage<Float> solve_watertight_stage(const TriangleData& tri,
                                                                   const TriangleRay<Float>& r,
                                                                   const simd::Mask<Float>& live) {
    WatertightStage<Float> s;
    s.valid = solve_watertight_stage(tri, r, live, s.t_scaled, s.det);
    return s;
}

template <class Float>
[[nodiscard]] RT_INLINE Watertight<Float> solve_watertight(const TriangleData& tri, const TriangleRay<Float>& r,
                                                        const simd::Mask<Float>& live = simd::Mask<Float>(true)) {
    Float t_scaled, det;  // not a WatertightStage: see watertight_stage
    Watertight<Float> out;
    out.valid = solve_watertight_stage(tri, r, live, t_scaled, det);
    out.t = t_scaled / det;
    return out;
}

/// Nearest hit with triangle `tri` (id `prim`) by the watertight test; updates lanes in
/// `active` that hit it closer than `hit` within (t_min, hit.t); returns those lanes.
template <class Float, IdOrder order = IdOrder::any>
[[nodiscard]] RT_INLINE simd::Mask<Float> intersect(const TriangleData& tri, std::int32_t prim,
                                                 const TriangleRay<Float>& ray, Hit<Float>& hit,
                                                 simd::Mask<Float> active) {
    const Watertight<Float> s = solve_watertight(tri, ray, active);
    active = active && s.valid && s.t > ray.t_min && closer<Float, order>(hit, s.t, prim);
    hit.t = simd::select(active, s.t, hit.t);
    hit.prim = simd::select(active, simd::Int<Float>(prim), hit.prim);
    return active;
}

template <class Float, IdOrder order = IdOrder::any>
[[nodiscard]] RT_INLINE simd::Mask<Float> intersect(const TriangleData& tri, std::int32_t prim, const Ray<Float>& ray,
                                                 Hit<Float>& hit, simd::Mask<Float> active) {
    return intersect<Float, order>(tri, prim, prepare_triangle_ray(ray), hit, active);
}

/// Any hit in (t_min, t_max) for lanes in `active`.
template <class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> occludes(const TriangleData& tri, const TriangleRay<Float>& ray,
                                                const Float& t_max, simd::Mask<Float> active) {
    const Watertight<Float> s = solve_watertight(tri, ray, active);
    return active && s.valid && s.t > ray.t_min && s.t < t_max;
}

template <class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> occludes(const TriangleData& tri, const Ray<Float>& ray, const Float& t_max,
                                                simd::Mask<Float> active) {
    return occludes(tri, prepare_triangle_ray(ray), t_max, active);
}

[[nodiscard]] inline TriangleData triangle_at(const Triangles& t, std::size_t i) {
    return {Float3{t.ax[i], t.ay[i], t.az[i]}, Float3{t.bx[i], t.by[i], t.bz[i]}, Float3{t.cx[i], t.cy[i], t.cz[i]}};
}

template <>
struct KindTests<TriangleKind> {
    /// One ray for group tests: its origin and the watertight test's axes and shear, as
    /// prepare_triangle_ray chooses them at width 1.
    struct One {
        float org[3];
        int kx, ky, kz;
        float sx, sy, sz;
    };
    [[nodiscard]] RT_INLINE static One one(const Ray<float>& ray) {
        const TriangleRay<float> t = prepare_triangle_ray(ray);  // one lane: always uniform
        return {{ray.org.x, ray.org.y, ray.org.z}, t.kx, t.ky, t.kz, t.sx, t.sy, t.sz};
    }

    /// SIMD: the ray broadcast, triangles c .. c + width of the group in lanes; the vertices
    /// are permuted by row index (one permutation for the one ray).
    template <class Float>
    [[nodiscard]] RT_INLINE static simd::Mask<Float> group(const TriangleGroup& g, int c, const One& r,
                                                           const simd::Mask<Float>& live, Float& t) {
        const auto vertex = [&](int v) {
            return Vec3<Float>{simd::load_row<Float>(g.v[3 * v + r.kx] + c) - Float(r.org[r.kx]),
                               simd::load_row<Float>(g.v[3 * v + r.ky] + c) - Float(r.org[r.ky]),
                               simd::load_row<Float>(g.v[3 * v + r.kz] + c) - Float(r.org[r.kz])};
        };
        const Watertight<Float> w =
            watertight_sheared(vertex(0), vertex(1), vertex(2), Float(r.sx), Float(r.sy), Float(r.sz), live);
        t = w.t;
        return w.valid;
    }

    /// SIMD: the permutation and shear once per packet, not once per triangle.
    template <class Float>
    [[nodiscard]] RT_INLINE static TriangleRay<Float> packet(const Ray<Float>& ray) {
        return prepare_triangle_ray(ray);
    }
    /// The broadcast test in two stages, for list scans that overlap consecutive triangles
    /// (geometry/list_scan.h): `first` up to the edge functions and the scaled t, `second` the
    /// division and the lanes hit after t_min. Together the operations of solve_watertight.
    template <class Float>
    using Stage = WatertightStage<Float>;
    template <class Float>
    [[nodiscard]] RT_INLINE static Stage<Float> first(const TriangleData& tri, const TriangleRay<Float>& ray,
                                                      const simd::Mask<Float>& live) {
        return solve_watertight_stage(tri, ray, live);
    }
    template <class Float>
    [[nodiscard]] RT_INLINE static simd::Mask<Float> second(const Stage<Float>& s, const TriangleRay<Float>& ray,
                                                            Float& t) {
        const Watertight<Float> w = watertight_finish(s);
        t = w.t;
        return w.valid && t > ray.t_min;
    }
    /// The same for a packet of one known permutation (AxesRay).
    template <class Float, class A>
    [[nodiscard]] RT_INLINE static Stage<Float> first(const TriangleData& tri, const AxesRay<A, Float>& r,
                                                      const simd::Mask<Float>& live) {
        return watertight_stage_axes<A>(tri, r, live);
    }
    template <class Float, class A>
    [[nodiscard]] RT_INLINE static simd::Mask<Float> second(const Stage<Float>& s, const AxesRay<A, Float>& r,
                                                            Float& t) {
        return second<Float>(s, r.ray, t);
    }
    /// The filtered list scan (geometry/list_scan.h, closest_in_list_filtered): the first
    /// stage kept as two rows of lanes, the scaled t (NaN in the lanes outside `valid`: their
    /// quotient is NaN, after no t_min) and det; the second stage divides and compares with
    /// t_min. Together the operations and the lanes of `first` and `second`.
    static constexpr bool filtered = true;
    static constexpr int stage_rows = 2;
    template <class Float, class P>
    [[nodiscard]] RT_INLINE static simd::Mask<Float> first_kept(const TriangleData& tri, const P& ray,
                                                                const simd::Mask<Float>& live, float* row) {
        Float t_scaled, det;  // not a Stage: see watertight_stage
        const simd::Mask<Float> valid = first_values<Float>(tri, ray, live, t_scaled, det);
        simd::store<Float>(row, simd::select(valid, t_scaled, Float(std::numeric_limits<float>::quiet_NaN())));
        simd::store<Float>(row + simd::lanes<Float>, det);
        return valid;
    }
    template <class Float>
    [[nodiscard]] RT_INLINE static simd::Mask<Float> first_values(const TriangleData& tri, const TriangleRay<Float>& ray,
                                                                  const simd::Mask<Float>& live, Float& t_scaled,
                                                                  Float& det) {
        return solve_watertight_stage(tri, ray, live, t_scaled, det);
    }
    template <class Float, class A>
    [[nodiscard]] RT_INLINE static simd::Mask<Float> first_values(const TriangleData& tri, const AxesRay<A, Float>& r,
                                                                  const simd::Mask<Float>& live, Float& t_scaled,
                                                                  Float& det) {
        return watertight_stage_axes<A>(tri, r, live, t_scaled, det);
    }
    template <class Float, class P>
    [[nodiscard]] RT_INLINE static simd::Mask<Float> second_kept(const float* row, const P& ray, Float& t) {
        t = simd::load<Float>(row) / simd::load<Float>(row + simd::lanes<Float>);
        return t > t_min_of(ray);
    }
    template <class Float>
    [[nodiscard]] RT_INLINE static const Float& t_min_of(const TriangleRay<Float>& r) { return r.t_min; }
    template <class Float, class A>
    [[nodiscard]] RT_INLINE static const Float& t_min_of(const AxesRay<A, Float>& r) { return r.ray.t_min; }
    /// Calls `f` with the packet `r` as the list scans should see it: an AxesRay when its lanes
    /// share one permutation (six copies of the scan, one branch per list), else `r` itself.
    template <class Float, class F>
    RT_INLINE static void scan(const TriangleRay<Float>& r, F&& f) {
        if (r.uniform) with_axes(r, [&](auto axes) RT_INLINE_LAMBDA { f(axes_ray<decltype(axes)>(r)); });
        else f(r);
    }
    [[nodiscard]] RT_INLINE static TriangleData in_group(const TriangleGroup& g, int k) {
        return {{g.v[0][k], g.v[1][k], g.v[2][k]}, {g.v[3][k], g.v[4][k], g.v[5][k]}, {g.v[6][k], g.v[7][k], g.v[8][k]}};
    }
    [[nodiscard]] static TriangleData at(const Triangles& t, std::size_t i) { return triangle_at(t, i); }
};

RT_ISA_END
}  // namespace rt
