// Ray-sphere intersection (FoCG 4.4.1): rays in lanes against one broadcast sphere, and one ray
// against a leaf group of spheres in lanes (the sphere kind's tests; its data: geometry/spheres.h).
#pragma once

#include "geometry/kind_tests.h"
#include "geometry/spheres.h"

namespace rt {
RT_ISA_BEGIN

/// A sphere broadcast to every lane.
struct SphereData {
    Float3 center;
    float radius;
};

/// The ray parameter of the first hit after t_min (the near root, else the far one) and the
/// lanes where the line meets the sphere. `ray.dir` must be unit length, so the quadratic's
/// a is 1 and its half-b is h = d.(c - e). The discriminant is computed as r^2 - |oc - h d|^2
/// (the squared distance from the centre to the line), not h^2 - (|oc|^2 - r^2): the textbook
/// form cancels catastrophically for far-away spheres and reports grazing hits that miss by
/// more than the sphere's radius (Haines et al., Ray Tracing Gems ch. 7).
///
/// In two steps: sphere_meet up to the discriminant, sphere_root the square root and the root.
template <class Float>
struct SphereMeet {
    Float h;                  ///< d.(c - e)
    Float disc;               ///< r^2 - |oc - h d|^2: the line meets the sphere where disc >= 0
    simd::Mask<Float> meets;  ///< disc >= 0
};

/// h and disc of SphereMeet, into `h` and `disc`.
template <class Float>
RT_INLINE void sphere_h_disc(const Vec3<Float>& center, const Float& radius2, const Vec3<Float>& org,
                             const Vec3<Float>& dir, Float& h, Float& disc) {
    const Vec3<Float> oc = center - org;
    h = dot(dir, oc);
    const Vec3<Float> off_axis = oc - dir * h;
    disc = radius2 - dot(off_axis, off_axis);
}

template <class Float>
[[nodiscard]] RT_INLINE SphereMeet<Float> sphere_meet(const Vec3<Float>& center, const Float& radius2,
                                                   const Vec3<Float>& org, const Vec3<Float>& dir) {
    Float h, disc;
    sphere_h_disc(center, radius2, org, dir, h, disc);
    return {h, disc, disc >= Float(0.f)};
}

/// The near root if it lies after t_min, else the far one (meaningful where m.meets), and in
/// `ahead` the lanes where that root lies after t_min.
template <class Float>
[[nodiscard]] RT_INLINE Float sphere_root(const Float& h, const Float& disc, const Float& t_min,
                                       simd::Mask<Float>& ahead) {
    // SIMD: maxps, not max's compare and select: maxps(a, b) is a > b ? a : b, max's own rule,
    // for every input (NaN and signed zeros included), without the compare into a mask register
    // and the masked move on the chain to the square root (about 5 cycles on AVX-512).
    const Float root = simd::sqrt(simd::fast_max(disc, Float(0.f)));
    const Float near = h - root, far = h + root;
    const simd::Mask<Float> near_ahead = near > t_min;
    const Float t = simd::select(near_ahead, near, far);
    // The lanes where t > t_min. SIMD: from the two roots side by side rather than one compare
    // after the select (a shorter chain); one ray compares t, without a second branch.
    if constexpr (simd::is_scalar<Float>) ahead = t > t_min;
    else ahead = near_ahead || far > t_min;
    return t;
}

template <class Float>
[[nodiscard]] RT_INLINE Float sphere_root(const SphereMeet<Float>& m, const Float& t_min, simd::Mask<Float>& ahead) {
    return sphere_root(m.h, m.disc, t_min, ahead);
}

/// The whole test (the two steps above): the lanes that meet the sphere, and their t.
template <class Float>
RT_INLINE simd::Mask<Float> sphere_t(const Vec3<Float>& center, const Float& radius2, const Vec3<Float>& org,
                                  const Vec3<Float>& dir, const Float& t_min, Float& t) {
    const SphereMeet<Float> m = sphere_meet(center, radius2, org, dir);
    if (simd::none(m.meets)) return m.meets;  // SIMD: skips sqrt only when every lane missed
    simd::Mask<Float> ahead;
    t = sphere_root(m, t_min, ahead);
    return m.meets;
}

/// The same with one sphere broadcast to every lane (rays in lanes). SIMD: the BVH's leaf groups
/// call the form above with spheres in lanes and the ray broadcast: the same operations on
/// the same values, so both give the same bits.
template <class Float>
RT_INLINE simd::Mask<Float> sphere_t(const SphereData& s, const Ray<Float>& ray, Float& t) {
    return sphere_t(Vec3<Float>(s.center), Float(s.radius * s.radius), ray.org, ray.dir, ray.t_min, t);
}

/// One sphere of a list for the staged list scan: its centre and its radius squared as
/// Spheres::radius2 holds it (radius * radius, the product every other test forms).
struct StagedSphere {
    float cx, cy, cz, radius2;
};

/// intersect's steps after its early exit for the staged list scan (KindTests<SphereKind>::finish),
/// from h and miss = |oc - h d|^2 - r^2, the discriminant negated (KindTests<SphereKind>::meet):
/// the lanes of `meets` (miss <= 0) whose root after t_min is closer than `hit` (see `closer`)
/// are updated; returns those lanes. The same bits as intersect on those lanes:
/// - miss is disc negated exactly (x - y is -(y - x) in IEEE 754 round-to-nearest), and never
///   -0 (|off|^2 is a sum of squares, r^2 >= 0), so sqrt(0 - miss) is sphere_root's
///   sqrt(max(disc, 0)) wherever miss <= 0 (disc = +0 included: max gives +0);
/// - t > t_min after the select is sphere_root's `near > t_min || far > t_min` (the select
///   takes near exactly where near > t_min): one compare into the mask instead of a compare and
///   two mask operations (tests/kern_test.cpp, "[staged]", checks both against intersect).
template <class Float, IdOrder order = IdOrder::any>
[[nodiscard]] RT_INLINE simd::Mask<Float> sphere_closer(const Float& h, const Float& miss, std::int32_t prim,
                                                     const Ray<Float>& ray, Hit<Float>& hit,
                                                     simd::Mask<Float> meets) {
    const Float root = simd::sqrt(Float(0.f) - miss);
    const Float near = h - root, far = h + root;
    const Float t = simd::select(near > ray.t_min, near, far);
    meets = meets && t > ray.t_min && closer<Float, order>(hit, t, prim);
    hit.t = simd::select(meets, t, hit.t);
    hit.prim = simd::select(meets, simd::Int<Float>(prim), hit.prim);
    return meets;
}

/// Nearest hit of each ray with sphere `s` (id `prim`); `ray.dir` must be unit length.
/// Lanes in `active` whose hit in (t_min, hit.t) is closer (see `closer`) are updated;
/// returns those lanes.
template <class Float, IdOrder order = IdOrder::any>
[[nodiscard]] RT_INLINE simd::Mask<Float> intersect(const SphereData& s, std::int32_t prim, const Ray<Float>& ray,
                                                 Hit<Float>& hit, simd::Mask<Float> active) {
    // SIMD: h and disc as two values, not a SphereMeet: GCC kept that struct in memory, two
    // 64-byte stores per sphere at AVX-512 that nothing read (docs/benchmarks.md, "Primitive
    // kernels, session 7").
    Float h, disc;
    sphere_h_disc(Vec3<Float>(s.center), Float(s.radius * s.radius), ray.org, ray.dir, h, disc);
    active = active && disc >= Float(0.f);  // SphereMeet::meets
    if (simd::none(active)) return active;  // SIMD: skips sqrt only when every lane missed
    simd::Mask<Float> ahead;
    const Float t = sphere_root(h, disc, ray.t_min, ahead);
    active = active && ahead && closer<Float, order>(hit, t, prim);
    hit.t = simd::select(active, t, hit.t);
    hit.prim = simd::select(active, simd::Int<Float>(prim), hit.prim);
    return active;
}

/// Any hit in (t_min, t_max): true for lanes in `active` that the sphere blocks.
template <class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> occludes(const SphereData& s, const Ray<Float>& ray, const Float& t_max,
                                                simd::Mask<Float> active) {
    Float h, disc;  // not a SphereMeet: see intersect
    sphere_h_disc(Vec3<Float>(s.center), Float(s.radius * s.radius), ray.org, ray.dir, h, disc);
    active = active && disc >= Float(0.f);
    if (simd::none(active)) return active;
    simd::Mask<Float> ahead;
    const Float t = sphere_root(h, disc, ray.t_min, ahead);
    return active && ahead && t < t_max;
}

[[nodiscard]] inline SphereData sphere_at(const Spheres& s, std::size_t i) {
    return {Float3{s.cx[i], s.cy[i], s.cz[i]}, s.radius[i]};
}

template <>
struct KindTests<SphereKind> {
    /// One ray for group tests: its origin, direction and t_min.
    struct One {
        float org[3], dir[3], t_min;
    };
    [[nodiscard]] RT_INLINE static One one(const Ray<float>& ray) {
        return {{ray.org.x, ray.org.y, ray.org.z}, {ray.dir.x, ray.dir.y, ray.dir.z}, ray.t_min};
    }

    /// SIMD: the ray broadcast, spheres c .. c + width of the group in lanes.
    template <class Float>
    [[nodiscard]] RT_INLINE static simd::Mask<Float> group(const SphereGroup& g, int c, const One& r,
                                                           const simd::Mask<Float>& /*live*/, Float& t) {
        const Vec3<Float> center{simd::load_row<Float>(g.v[0] + c), simd::load_row<Float>(g.v[1] + c),
                                 simd::load_row<Float>(g.v[2] + c)};
        const Float radius = simd::load_row<Float>(g.v[3] + c);
        const Vec3<Float> org{Float(r.org[0]), Float(r.org[1]), Float(r.org[2])};
        const Vec3<Float> dir{Float(r.dir[0]), Float(r.dir[1]), Float(r.dir[2])};
        t = Float(0.f);
        return sphere_t(center, radius * radius, org, dir, Float(r.t_min), t);
    }

    /// Rays in lanes need no preparation for spheres.
    template <class Float>
    [[nodiscard]] RT_INLINE static const Ray<Float>& packet(const Ray<Float>& ray) {
        return ray;
    }
    [[nodiscard]] RT_INLINE static SphereData in_group(const SphereGroup& g, int k) {
        return {{g.v[0][k], g.v[1][k], g.v[2][k]}, g.v[3][k]};
    }
    [[nodiscard]] static SphereData at(const Spheres& s, std::size_t i) { return sphere_at(s, i); }

    /// The broadcast test in two steps for the staged list scan (geometry/list_scan.h,
    /// StagedTest): `meet` is intersect's first step on a StagedSphere (h and the discriminant
    /// negated into `h`, `miss`; returns the lanes of `active` that meet the sphere), `finish` its
    /// second (sphere_closer). The same bits as intersect (see sphere_closer).
    static constexpr bool staged = true;
    /// Whether the list has its radius2 row (Spheres::add fills it); a list without it is
    /// scanned by intersect.
    [[nodiscard]] static bool staged_ready(const Spheres& s) { return s.radius2.size() == s.size(); }
    [[nodiscard]] static StagedSphere staged_at(const Spheres& s, std::size_t i) {
        return {s.cx[i], s.cy[i], s.cz[i], s.radius2[i]};
    }
    /// The rays of a staged scan: the packet, its origin negated once per list.
    template <class Float>
    struct StagedRay {
        const Ray<Float>& ray;
        Vec3<Float> neg_org;
    };
    template <class Float>
    [[nodiscard]] RT_INLINE static StagedRay<Float> staged_ray(const Ray<Float>& ray) {
        return {ray, -ray.org};
    }
    /// oc = c - e, h = d.oc and miss = |oc - h d|^2 - r^2 (sphere_h_disc's disc negated); the
    /// lanes of `active` with miss <= 0 (disc >= 0: NaN neither). SIMD: oc = c + (-e), which
    /// IEEE 754 defines as c - e (the same bits, signed zeros included; a NaN lane of e stays
    /// NaN), and miss = |off|^2 - r^2 rather than r^2 - |off|^2: each of the four takes its
    /// broadcast sphere value as its memory operand ({1to16} at AVX-512), one instruction for the
    /// broadcast and the operation, where r^2 - |off|^2 needs the broadcast in a register.
    template <class Float>
    [[nodiscard]] RT_INLINE static simd::Mask<Float> meet(const StagedSphere& s, const StagedRay<Float>& r,
                                                          const simd::Mask<Float>& active, Float& h, Float& miss) {
        const Vec3<Float> oc{Float(s.cx) + r.neg_org.x, Float(s.cy) + r.neg_org.y, Float(s.cz) + r.neg_org.z};
        const Vec3<Float>& dir = r.ray.dir;
        h = dot(dir, oc);
        const Vec3<Float> off_axis = oc - dir * h;
        miss = dot(off_axis, off_axis) - Float(s.radius2);
        return active && miss <= Float(0.f);
    }
    template <class Float, IdOrder order>
    RT_INLINE static void finish(const Float& h, const Float& miss, std::int32_t prim, const StagedRay<Float>& r,
                                 Hit<Float>& hit, const simd::Mask<Float>& meets) {
        (void)sphere_closer<Float, order>(h, miss, prim, r.ray, hit, meets);
    }
};

/// Outward unit normal at a point p on the sphere: normalize(p - center).
template <class Float>
[[nodiscard]] inline Vec3<Float> sphere_normal(const Vec3<Float>& center, const Vec3<Float>& p) {
    return normalize(p - center);
}

RT_ISA_END
}  // namespace rt
