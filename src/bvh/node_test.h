// The node test: which children of a wide node a ray, or a packet of rays, may reach (slab test).
#pragma once

#include <cstddef>
#include <limits>

#include "bvh/wide.h"
#include "core/ray.h"

namespace rt {
RT_ISA_BEGIN

/// Far distances are widened by 1 + 2 gamma(3) so that the slab test never rejects a ray that
/// meets the box (Ize 2013, "Robust BVH ray traversal").
inline constexpr float slab_widening = 1.00000036f;

/// 1 / d per component; a (near) zero component becomes +-1e38, so that 0 * inv is 0, not NaN,
/// and any slab the origin is not inside ends beyond the float range of distances that matter
/// (|lo - o| * 1e38 overflows to inf above 3.4; below, it still exceeds 1e38 * |lo - o|).
template <class Float>
[[nodiscard]] inline Vec3<Float> safe_inverse(const Vec3<Float>& d) {
    const auto inv = [](const Float& c) {
        const Float big = simd::select(c < Float(0.f), Float(-1e38f), Float(1e38f));
        return simd::select(simd::abs(c) < Float(1e-38f), big, Float(1.f) / c);
    };
    return {inv(d.x), inv(d.y), inv(d.z)};
}

/// The slab test, the one body for every case: per lane, the ray meets the box between planes
/// p0 and p1 (per axis) within (t_min, t_far), widened as above; `near` is its entry
/// distance. If `ordered`, p0 is every lane's near plane (the direction's sign is known per
/// axis: Williams et al. 2005, "An efficient and robust ray-box intersection algorithm");
/// else each lane takes the nearer of the two planes, for lanes whose signs differ.
/// SIMD: lanes are either 8 children against one ray, or one child against a packet of rays.
template <class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> slab_test(bool ordered, const Vec3<Float>& p0, const Vec3<Float>& p1,
                                                    const Vec3<Float>& org, const Vec3<Float>& inv, const Float& t_min,
                                                    const Float& t_far, Float& near) {
    using simd::fast_max, simd::fast_min;
    const Float x0 = (p0.x - org.x) * inv.x, x1 = (p1.x - org.x) * inv.x;
    const Float y0 = (p0.y - org.y) * inv.y, y1 = (p1.y - org.y) * inv.y;
    const Float z0 = (p0.z - org.z) * inv.z, z1 = (p1.z - org.z) * inv.z;
    Float exit;
    if (ordered) {
        near = fast_max(fast_max(x0, y0), fast_max(z0, t_min));
        exit = fast_min(fast_min(x1, y1), fast_min(z1, t_far));
    } else {
        near = fast_max(fast_max(fast_min(x0, x1), fast_min(y0, y1)), fast_max(fast_min(z0, z1), t_min));
        exit = fast_min(fast_min(fast_max(x0, x1), fast_max(y0, y1)), fast_min(fast_max(z0, z1), t_far));
    }
    return near <= exit * Float(slab_widening);
}

/// One ray prepared for node tests: reciprocal direction and the offset of each axis's near
/// plane row in a node (0: lo, 8: hi).
struct NodeRay {
    float org[3], inv[3], t_min;
    int near_row[3];
};

/// The node ray of origin `org`, reciprocal direction `inv` (safe_inverse of the direction) and
/// `t_min`.
[[nodiscard]] inline NodeRay node_ray_of(const Vec3<float>& org, const Vec3<float>& inv, float t_min) {
    NodeRay r;
    const float o[3] = {org.x, org.y, org.z};
    const float iv[3] = {inv.x, inv.y, inv.z};
    for (int a = 0; a < 3; ++a) {
        r.org[a] = o[a];
        r.inv[a] = iv[a];
        r.near_row[a] = iv[a] < 0.f ? wide_arity : 0;
    }
    r.t_min = t_min;
    return r;
}

[[nodiscard]] inline NodeRay prepare_node_ray(const Ray<float>& ray) {
    return node_ray_of(ray.org, safe_inverse(ray.dir), ray.t_min);
}

/// SIMD: children per chunk of a node or leaf group: 8, or 4 on SSE, or 1 at width 1.
template <class Float>
inline constexpr int row_lanes = simd::lanes<Float> < wide_arity ? simd::lanes<Float> : wide_arity;

/// One ray, children in lanes: bit k set for each child k of `node` that `r` may reach before
/// `t_far`; near[k] is its entry distance (set for those children only). SIMD: an AVX-512
/// register tests the 8 children in its low half; narrower lanes (SSE, width 1) test chunk by
/// chunk up to the last used slot (a node's children fill its first slots, bvh/wide.h; unused
/// slots would fail every slab test anyway).
template <class Float>
[[nodiscard]] RT_INLINE std::uint32_t hit_children(const WideNode& node, const NodeRay& r, float t_far,
                                                   float* near /* 16, aligned 64 */) {
    constexpr int step = row_lanes<Float>;
    const int n[3] = {r.near_row[0], r.near_row[1], r.near_row[2]};
    const Vec3<Float> org{Float(r.org[0]), Float(r.org[1]), Float(r.org[2])};
    const Vec3<Float> inv{Float(r.inv[0]), Float(r.inv[1]), Float(r.inv[2])};
    // The slots up to the last used one (counted from the end: nodes are mostly full).
    int used = wide_arity;
    if constexpr (step < wide_arity)
        while (used > 1 && node.child[used - 1] == wide_empty) --used;
    std::uint32_t hits = 0;
    for (int c = 0; c < used; c += step) {
        const Vec3<Float> p0{simd::load_row<Float>(node.x + n[0] + c), simd::load_row<Float>(node.y + n[1] + c),
                             simd::load_row<Float>(node.z + n[2] + c)};
        const Vec3<Float> p1{simd::load_row<Float>(node.x + (wide_arity - n[0]) + c),
                             simd::load_row<Float>(node.y + (wide_arity - n[1]) + c),
                             simd::load_row<Float>(node.z + (wide_arity - n[2]) + c)};
        Float t_near;
        const simd::Mask<Float> m = slab_test(true, p0, p1, org, inv, Float(r.t_min), Float(t_far), t_near);
        simd::store<Float>(near + c, t_near);
        hits |= simd::bitmask(m) << c;
    }
    return hits & ((1u << wide_arity) - 1);
}

/// One ray prepared for the node tests of the one-ray walk at the width of `Float`: origin,
/// reciprocal direction and t_min in every lane, and per axis the index of its near and far
/// plane rows in a node (near_row and wide_arity - near_row of NodeRay). SIMD: made once per
/// query and read from memory where the node test needs them, so a node does not broadcast the
/// ray again or recompute the row offsets (docs/benchmarks.md, "One-ray walk, session 8").
template <class Float>
struct NodeLanes {
    Float org[3], inv[3], t_min;
    std::ptrdiff_t near[3], far[3];
};

template <class Float>
[[nodiscard]] inline NodeLanes<Float> node_lanes(const NodeRay& r) {
    NodeLanes<Float> l;
    for (int a = 0; a < 3; ++a) {
        l.org[a] = Float(r.org[a]);
        l.inv[a] = Float(r.inv[a]);
        l.near[a] = r.near_row[a];
        l.far[a] = wide_arity - r.near_row[a];
    }
    l.t_min = Float(r.t_min);
    return l;
}

/// hit_children for a ray prepared as NodeLanes: the same slab test on the same values, so the
/// same children and entry distances.
template <class Float>
[[nodiscard]] RT_INLINE std::uint32_t hit_children(const WideNode& node, const NodeLanes<Float>& r, float t_far,
                                                   float* near /* 16, aligned 64 */) {
    constexpr int step = row_lanes<Float>;
    const Vec3<Float> org{r.org[0], r.org[1], r.org[2]};
    const Vec3<Float> inv{r.inv[0], r.inv[1], r.inv[2]};
    int used = wide_arity;
    if constexpr (step < wide_arity)
        while (used > 1 && node.child[used - 1] == wide_empty) --used;
    std::uint32_t hits = 0;
    for (int c = 0; c < used; c += step) {
        const Vec3<Float> p0{simd::load_row<Float>(node.x + r.near[0] + c), simd::load_row<Float>(node.y + r.near[1] + c),
                             simd::load_row<Float>(node.z + r.near[2] + c)};
        const Vec3<Float> p1{simd::load_row<Float>(node.x + r.far[0] + c), simd::load_row<Float>(node.y + r.far[1] + c),
                             simd::load_row<Float>(node.z + r.far[2] + c)};
        Float t_near;
        const simd::Mask<Float> m = slab_test(true, p0, p1, org, inv, r.t_min, Float(t_far), t_near);
        simd::store<Float>(near + c, t_near);
        hits |= simd::bitmask(m) << c;
    }
    return hits & ((1u << wide_arity) - 1);
}

/// The largest lane of `x` among `lanes`, or -inf if none; a NaN lane counts as +inf (so a
/// bound built from it never rejects what that lane's own test would accept).
/// SIMD: a tree of maxps over register halves (a lane loop cost 16 instructions per value).
template <class Float>
[[nodiscard]] inline float lane_max(const Float& x, const simd::Mask<Float>& lanes) {
    constexpr float inf = std::numeric_limits<float>::infinity();
    const Float v = simd::select(lanes, simd::select(x == x, x, Float(inf)), Float(-inf));
    const auto max4 = [](__m128 m) {
        m = _mm_max_ps(m, _mm_movehl_ps(m, m));
        return _mm_cvtss_f32(_mm_max_ss(m, _mm_shuffle_ps(m, m, 1)));
    };
    if constexpr (simd::lanes<Float> == 16) {
        return _mm512_reduce_max_ps(v);
    } else if constexpr (simd::lanes<Float> == 8) {
        const __m256 r = v;
        return max4(_mm_max_ps(_mm256_castps256_ps128(r), _mm256_extractf128_ps(r, 1)));
    } else if constexpr (simd::lanes<Float> == 4) {
        return max4(v);
    } else {
        alignas(64) float l[simd::lanes<Float>];
        simd::store<Float>(l, v);
        float m = -inf;
        for (int k = 0; k < simd::lanes<Float>; ++k) m = l[k] > m ? l[k] : m;
        return m;
    }
}

/// The smallest lane of `x` among `lanes`, or +inf if none; a NaN lane counts as -inf.
template <class Float>
[[nodiscard]] inline float lane_min(const Float& x, const simd::Mask<Float>& lanes) {
    return -lane_max<Float>(-x, lanes);
}

/// A packet whose lanes' directions share their signs on each axis (the ordered plan), bounded
/// per axis over its live lanes: origins in [o_lo, o_hi], reciprocal directions in [inv_lo, inv_hi]
/// (one sign), entry distances from t_min. Interval arithmetic on the slab distances then gives,
/// per child box, a lower bound of every lane's entry distance and an upper bound of every
/// lane's exit distance, so one 8-wide slab test rejects the children no lane reaches
/// (Boulos, Wald, Shirley, Parker 2006, "Geometric and arithmetic culling methods for entire ray
/// packets": the "IA" test).
struct PacketBounds {
    float o_near[3];  ///< per axis: the origin bound that makes the entry distance smallest (o_hi if the direction is positive)
    float o_far[3];   ///< the other bound: it makes the exit distance largest
    float inv_lo[3], inv_hi[3];
    float t_min;
    int near_row[3];  ///< as in NodeRay: 0 (positive direction, near plane lo) or 8
};

/// The bounds of the lanes of `live` of an ordered packet (`near_row` from plan_packet); false,
/// `b` then unspecified, if some bound is not finite (no live lane, or a NaN or infinite origin or
/// reciprocal direction in a live lane: the caller then culls nothing). The values are lane_min's
/// and lane_max's of each quantity (a NaN t_min counts as -inf).
/// SIMD: the finite check on the lanes first, then the 13 reductions (a minimum as minus the
/// maximum of the negated lanes) in one lane_max_16, whose tree is shared by all of them
/// (docs/benchmarks.md, "spheres_2000, session 10": one tree and one NaN select per value,
/// then a finite check per bound, were a fifth of an ordered camera packet's query).
template <class Float>
[[nodiscard]] inline bool bound_packet(const Ray<Float>& ray, const Vec3<Float>& inv, const simd::Mask<Float>& live,
                                       const int near_row[3], PacketBounds& b) {
    constexpr float inf = std::numeric_limits<float>::infinity();
    const Float* x[6] = {&ray.org.x, &ray.org.y, &ray.org.z, &inv.x, &inv.y, &inv.z};
    // x - x is 0 exactly when x is finite (NaN and +-inf give NaN).
    simd::Mask<Float> finite = live;
    for (const Float* v : x) finite = finite && *v - *v == Float(0.f);
    if (simd::none(live) || simd::bitmask(finite) != simd::bitmask(live)) return false;
    // Rows 0-2: the origins' maxima; 3-5: minus their minima; 6-8, 9-11: the same of the
    // reciprocal directions; 12: minus the least t_min; 13-15 repeat row 12. Lanes outside
    // `live` are -inf, which no maximum takes.
    const Float none(-inf);
    Float rows[16];
    for (int a = 0; a < 3; ++a) {
        rows[a] = simd::select(live, *x[a], none);
        rows[3 + a] = simd::select(live, -*x[a], none);
        rows[6 + a] = simd::select(live, *x[3 + a], none);
        rows[9 + a] = simd::select(live, -*x[3 + a], none);
    }
    rows[12] = rows[13] = rows[14] = rows[15] =
        simd::select(live, simd::select(ray.t_min == ray.t_min, -ray.t_min, Float(inf)), none);
    alignas(64) float m[16];
    simd::lane_max_16<Float>(rows, m);
    for (int a = 0; a < 3; ++a) {
        const float lo = -m[3 + a], hi = m[a];
        const bool positive = near_row[a] == 0;
        b.o_near[a] = positive ? hi : lo;
        b.o_far[a] = positive ? lo : hi;
        b.inv_lo[a] = -m[9 + a];
        b.inv_hi[a] = m[6 + a];
        b.near_row[a] = near_row[a];
    }
    b.t_min = -m[12];
    return true;
}

/// SIMD: boxes in lanes (the children of a node, or the primitives of a leaf group): the lanes
/// whose box some lane of the packet bounded by `b` may reach before `t_far` (at least every
/// lane's far distance). `near_plane` and `far_plane` hold per axis the boxes' planes the
/// packet enters and leaves by (the low plane where its direction is positive). Each bound is
/// the per-lane float expression of slab_test with an interval's end in place of the lane's
/// value; subtraction and multiplication round monotonically, so the bounds hold for the
/// rounded per-lane distances too.
template <class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> packet_reaches(const PacketBounds& b, const Vec3<Float>& near_plane,
                                                         const Vec3<Float>& far_plane, float t_far) {
    using simd::fast_max, simd::fast_min;
    Float entry(b.t_min), exit(t_far);
    const auto axis = [&](int a, const Float& near, const Float& far) RT_INLINE_LAMBDA {
        const Float lo(b.inv_lo[a]), hi(b.inv_hi[a]);
        const Float dn = near - Float(b.o_near[a]);
        const Float df = far - Float(b.o_far[a]);
        entry = fast_max(entry, fast_min(dn * lo, dn * hi));
        exit = fast_min(exit, fast_max(df * lo, df * hi));
    };
    axis(0, near_plane.x, far_plane.x);
    axis(1, near_plane.y, far_plane.y);
    axis(2, near_plane.z, far_plane.z);
    return entry <= exit * Float(slab_widening);
}

/// Bit k set for each child k of `node` that some lane of the packet bounded by `b` may reach
/// before `t_far` (at least every lane's far distance): a superset of the children whose
/// per-lane test (child_hits, ordered) passes for some lane (packet_reaches). SIMD: children in
/// lanes, as hit_children.
template <class Float>
[[nodiscard]] RT_INLINE std::uint32_t packet_children(const WideNode& node, const PacketBounds& b, float t_far) {
    constexpr int step = row_lanes<Float>;
    const int n[3] = {b.near_row[0], b.near_row[1], b.near_row[2]};
    int used = wide_arity;
    if constexpr (step < wide_arity)
        while (used > 1 && node.child[used - 1] == wide_empty) --used;
    std::uint32_t hits = 0;
    for (int c = 0; c < used; c += step) {
        const Vec3<Float> near_plane{simd::load_row<Float>(node.x + n[0] + c), simd::load_row<Float>(node.y + n[1] + c),
                                     simd::load_row<Float>(node.z + n[2] + c)};
        const Vec3<Float> far_plane{simd::load_row<Float>(node.x + (wide_arity - n[0]) + c),
                                    simd::load_row<Float>(node.y + (wide_arity - n[1]) + c),
                                    simd::load_row<Float>(node.z + (wide_arity - n[2]) + c)};
        hits |= simd::bitmask(packet_reaches<Float>(b, near_plane, far_plane, t_far)) << c;
    }
    return hits & ((1u << wide_arity) - 1);
}

/// A packet, rays in lanes: the lanes that may reach child k of `node` before `t_far`, and
/// their entry distances. If `ordered`, (nx, ny, nz) are the near plane rows all lanes share,
/// else 0 (each lane then takes the nearer plane of each pair).
template <class Float>
[[nodiscard]] RT_INLINE simd::Mask<Float> child_hits(const WideNode& node, int k, bool ordered, int nx, int ny, int nz,
                                                     const Ray<Float>& ray, const Vec3<Float>& inv, const Float& t_far,
                                                     Float& near) {
    const Vec3<Float> p0{Float(node.x[nx + k]), Float(node.y[ny + k]), Float(node.z[nz + k])};
    const Vec3<Float> p1{Float(node.x[wide_arity - nx + k]), Float(node.y[wide_arity - ny + k]),
                         Float(node.z[wide_arity - nz + k])};
    return slab_test(ordered, p0, p1, ray.org, inv, ray.t_min, t_far, near);
}

RT_ISA_END
}  // namespace rt
