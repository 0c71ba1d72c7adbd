// The kernels' reordered forms: the watertight test's permutation chosen by compile-time index
// (geometry/triangle.h, with_axes), the two-stage triangle test and its kept stage of the filtered
// list scan (KindTests<TriangleKind>::first / second / first_kept / second_kept,
// geometry/list_scan.h), the product that filters the double-precision check (simd::zero_or_nan)
// and the sphere's lanes after t_min, against the forms they replace, bit for bit.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <vector>

#include "geometry/all_kinds.h"
#include "test_util.h"

namespace {

using rt::test::Rng;
using V = rt::Vec3<float>;

constexpr float inf = std::numeric_limits<float>::infinity();

/// A unit direction whose largest component is on `axis` with sign `sign` (+1 or -1).
V dominant(Rng& rng, int axis, float sign) {
    float c[3] = {rng.uniform(-0.6f, 0.6f), rng.uniform(-0.6f, 0.6f), rng.uniform(-0.6f, 0.6f)};
    c[axis] = sign * rng.uniform(0.7f, 1.f);
    return rt::normalize(V(c[0], c[1], c[2]));
}

/// A random triangle near `p`: half of them with centroid `p` (so a ray through `p` hits them).
rt::TriangleData random_triangle(Rng& rng, const V& p) {
    const V e1 = rng.in_box(1.f), e2 = rng.in_box(1.f);
    const bool around = rng.chance(0.5);
    const V a = around ? p - e1 - e2 : p + rng.in_box(1.f);
    const V b = around ? p + e1 * 2.f - e2 : a + e1;
    const V c = around ? p - e1 + e2 * 2.f : a + e2;
    return {{a.x, a.y, a.z}, {b.x, b.y, b.z}, {c.x, c.y, c.z}};
}

/// A ray from the box of half-size 4 in a random direction (t_min 0), and a random triangle
/// near a point 0.5-4 along it (drawn in that order).
rt::TriangleData random_ray_and_triangle(Rng& rng, rt::Ray<float>& ray) {
    ray.org = rng.in_box(4.f);
    ray.dir = rng.unit();
    ray.t_min = 0.f;
    return random_triangle(rng, ray.org + ray.dir * rng.uniform(0.5f, 4.f));
}

TEST_CASE("with_axes picks the packet's own permutation, one case for each of the six", "[kern][axes]") {
    Rng rng(6101);
    int seen = 0;  // one bit per (kz, kx)
    for (int axis = 0; axis < 3; ++axis)
        for (const float sign : {1.f, -1.f}) {
            rt::Ray<float> ray;
            ray.org = rng.in_box(2.f);
            ray.dir = dominant(rng, axis, sign);
            const rt::TriangleRay<float> r = rt::prepare_triangle_ray(ray);
            REQUIRE(r.uniform);
            CHECK(r.kz == axis);
            rt::with_axes(r, [&](auto axes) {
                using A = decltype(axes);
                CHECK(A::kx == r.kx);
                CHECK(A::ky == r.ky);
                CHECK(A::kz == r.kz);
                seen |= 1 << (A::kz * 3 + A::kx);
            });
        }
    // (kz, kx): (0, 1) (0, 2) (1, 2) (1, 0) (2, 0) (2, 1): six distinct cases.
    CHECK(seen == ((1 << 1) | (1 << 2) | (1 << 5) | (1 << 3) | (1 << 6) | (1 << 7)));
}

TEST_CASE("the permutation by index gives the bits of the per-lane selects in each of the six cases",
          "[kern][axes]") {
    Rng rng(6102);
    int hits = 0, compared = 0;
    for (int axis = 0; axis < 3; ++axis)
        for (const float sign : {1.f, -1.f})
            for (int k = 0; k < 400; ++k) {
                rt::Ray<float> ray;
                ray.org = rng.in_box(3.f);
                ray.dir = dominant(rng, axis, sign);
                ray.t_min = 0.f;
                // A triangle around a point ahead of the ray, so that about half are hit.
                const rt::TriangleData tri = random_triangle(rng, ray.org + ray.dir * rng.uniform(1.f, 5.f));
                const rt::TriangleRay<float> by_index = rt::prepare_triangle_ray(ray);
                rt::TriangleRay<float> by_select = by_index;
                by_select.uniform = false;  // the per-lane selects of `permute`
                const rt::Watertight<float> a = rt::solve_watertight(tri, by_index);
                const rt::Watertight<float> b = rt::solve_watertight(tri, by_select);
                CAPTURE(axis, sign, k);
                REQUIRE(a.valid == b.valid);
                if (a.valid) {
                    CHECK(rt::test::bits(a.t) == rt::test::bits(b.t));
                    ++hits;
                }
                ++compared;
            }
    CHECK(compared == 6 * 400);
    CHECK(hits > 600);
}

TEST_CASE("the sphere test's lanes after t_min from both roots side by side are those of t > t_min",
          "[kern][stages]") {
    Rng rng(6103);
    int met = 0;
    for (int k = 0; k < 2000; ++k) {
        rt::Ray<float> ray;
        ray.org = rng.in_box(4.f);
        const V center = rng.in_box(4.f);
        const float radius = rng.uniform(0.1f, 2.f);
        ray.dir = rt::normalize(center + rng.unit() * (radius * rng.uniform(0.f, 1.3f)) - ray.org);
        ray.t_min = rng.chance(0.3) ? rng.uniform(0.f, 8.f) : 0.f;
        const rt::SphereMeet<float> m = rt::sphere_meet(center, radius * radius, ray.org, ray.dir);
        bool ahead = false;
        const float t = rt::sphere_root(m, ray.t_min, ahead);
        CAPTURE(k);
        if (!m.meets) continue;
        CHECK(ahead == (t > ray.t_min));
        // and the whole test, whose early exit and max are arranged differently, gives the same t
        float t_whole = 0.f;
        REQUIRE(rt::sphere_t(rt::SphereData{{center.x, center.y, center.z}, radius}, ray, t_whole));
        CHECK(rt::test::bits(t_whole) == rt::test::bits(t));
        ++met;
    }
    CHECK(met > 500);
}

TEST_CASE("the sphere's staged steps: h, miss and t of known hits and misses", "[kern][staged]") {
    using T = rt::KindTests<rt::SphereKind>;
    static_assert(rt::StagedTest<rt::SphereKind>);
    rt::Ray<float> ray;
    ray.org = V(0.f, 0.f, 0.f);
    ray.dir = V(0.f, 0.f, -1.f);
    ray.t_min = 0.f;
    const auto staged = T::staged_ray(ray);
    rt::Hit<float> hit;  // t = inf, no_hit
    // Unit sphere at (0, 0, -5): oc = (0, 0, -5), h = d.oc = 5, off-axis oc - d h = 0,
    // miss = |off|^2 - r^2 = 0 - 1 = -1 (disc = 1); root sqrt(0 - (-1)) = 1, near 5 - 1 = 4.
    float h = 0.f, miss = 0.f;
    REQUIRE(T::meet<float>(rt::StagedSphere{0.f, 0.f, -5.f, 1.f}, staged, true, h, miss));
    CHECK(h == 5.f);
    CHECK(miss == -1.f);
    T::finish<float, rt::IdOrder::rising>(h, miss, 7, staged, hit, true);
    CHECK(hit.t == 4.f);
    CHECK(hit.prim == 7);
    // Centre (0, 0.5, -5): h = 5, off-axis (0, 0.5, 0), miss = 0.25 - 1 = -0.75 (exact); t = 5 -
    // sqrt(0.75) = 4.13..., not closer than 4: the record keeps id 7.
    REQUIRE(T::meet<float>(rt::StagedSphere{0.f, 0.5f, -5.f, 1.f}, staged, true, h, miss));
    CHECK(h == 5.f);
    CHECK(miss == -0.75f);
    T::finish<float, rt::IdOrder::rising>(h, miss, 8, staged, hit, true);
    CHECK(hit.t == 4.f);
    CHECK(hit.prim == 7);
    rt::Hit<float> fresh;
    T::finish<float, rt::IdOrder::rising>(h, miss, 8, staged, fresh, true);
    CHECK(fresh.t == 5.f - std::sqrt(0.75f));
    CHECK(fresh.prim == 8);
    // Centre (0, 1, -5), radius 1: the line grazes it. off-axis (0, 1, 0), miss = 1 - 1 = +0, which
    // meets (disc >= 0); root sqrt(0 - 0) = 0, t = 5.
    REQUIRE(T::meet<float>(rt::StagedSphere{0.f, 1.f, -5.f, 1.f}, staged, true, h, miss));
    CHECK(rt::test::bits(miss) == rt::test::bits(0.f));
    rt::Hit<float> graze;
    T::finish<float, rt::IdOrder::rising>(h, miss, 9, staged, graze, true);
    CHECK(graze.t == 5.f);
    CHECK(graze.prim == 9);
    // Centre (0, 2, -5): off-axis (0, 2, 0), miss = 4 - 1 = 3: the line misses; not in `active`
    // either, no lane meets.
    CHECK_FALSE(T::meet<float>(rt::StagedSphere{0.f, 2.f, -5.f, 1.f}, staged, true, h, miss));
    CHECK(miss == 3.f);
    CHECK_FALSE(T::meet<float>(rt::StagedSphere{0.f, 0.f, -5.f, 1.f}, staged, false, h, miss));
    // The origin inside: centre (0, 0, 0), radius 2 (r^2 = 4): h = 0, miss = -4, root 2; near -2 is
    // not after t_min = 0, so t is the far root, 2.
    REQUIRE(T::meet<float>(rt::StagedSphere{0.f, 0.f, 0.f, 4.f}, staged, true, h, miss));
    CHECK(miss == -4.f);
    rt::Hit<float> inside;
    T::finish<float, rt::IdOrder::rising>(h, miss, 3, staged, inside, true);
    CHECK(inside.t == 2.f);
    CHECK(inside.prim == 3);
    // Both roots before t_min: the unit sphere at (0, 0, -5) has roots 4 and 6; from t_min = 7 on
    // it is not hit.
    rt::Ray<float> late = ray;
    late.t_min = 7.f;
    const auto staged_late = T::staged_ray(late);
    REQUIRE(T::meet<float>(rt::StagedSphere{0.f, 0.f, -5.f, 1.f}, staged_late, true, h, miss));
    rt::Hit<float> none;
    T::finish<float, rt::IdOrder::rising>(h, miss, 4, staged_late, none, true);
    CHECK(none.prim == rt::no_hit);
    CHECK(none.t == std::numeric_limits<float>::infinity());
}

TEST_CASE("Spheres::add fills radius2, and a list without it is scanned by intersect", "[kern][staged]") {
    rt::Spheres s;
    s.add(0.f, 0.f, -5.f, 0.75f, 2);
    s.add(0.f, 0.f, -8.f, 3.f, 1);
    REQUIRE(s.size() == 2);
    CHECK(s.radius2 == std::vector<float>{0.5625f, 9.f});  // 0.75^2 and 3^2, exact
    CHECK(s.material == std::vector<std::uint32_t>{2, 1});
    CHECK(rt::KindTests<rt::SphereKind>::staged_ready(s));
    // The same two spheres pushed field by field, without radius2: not staged, the same answer.
    // From the origin along -z: sphere 0's near root is 5 - 0.75 = 4.25, sphere 1's 8 - 3 = 5.
    rt::Spheres bare = s;
    bare.radius2.clear();
    CHECK_FALSE(rt::KindTests<rt::SphereKind>::staged_ready(bare));
    rt::Ray<float> ray;
    ray.org = V(0.f, 0.f, 0.f);
    ray.dir = V(0.f, 0.f, -1.f);
    ray.t_min = 0.f;
    for (const rt::Spheres* list : {&s, &bare}) {
        rt::Hit<float> hit;
        rt::closest_in_list<rt::SphereKind>(*list, 10, ray, hit, true);
        CHECK(hit.t == 4.25f);
        CHECK(hit.prim == 10);
    }
}

TEST_CASE("the sphere's staged steps give intersect's hit bit for bit, origins and centres on signed zeros",
          "[kern][staged]") {
    // The staged first step forms oc as c + (-e), intersect as c - e: IEEE 754 gives both the same
    // bits (see the triangle's v + (-o) case below), so h agrees; the staged miss is intersect's
    // disc negated, with r^2 from radius2 (the same product), and its root and t select agree
    // (sphere_closer). A tenth of the spheres graze the ray exactly (disc = 0 or nearly).
    using T = rt::KindTests<rt::SphereKind>;
    Rng rng(6107);
    const float zeros[] = {0.f, -0.f};
    int hits = 0;
    for (int k = 0; k < 4000; ++k) {
        rt::Ray<float> ray;
        const bool on_zeros = k % 4 == 0;
        ray.org = on_zeros ? V(zeros[rng.integer(0, 1)], zeros[rng.integer(0, 1)], zeros[rng.integer(0, 1)])
                           : rng.in_box(4.f);
        V c = rng.in_box(4.f);
        if (on_zeros) c.x = zeros[rng.integer(0, 1)], c.y = zeros[rng.integer(0, 1)];  // on the axis through e
        const float radius = rng.uniform(0.1f, 2.f);
        ray.dir = on_zeros && rng.chance(0.5) ? V(0.f, 0.f, c.z < 0.f ? -1.f : 1.f)
                                              : rt::normalize(c + rng.unit() * (radius * rng.uniform(0.f, 1.3f)) - ray.org);
        ray.t_min = rng.chance(0.3) ? rng.uniform(0.f, 8.f) : 0.f;
        if (k % 10 == 5) {  // grazing: off-axis (radius, 0, 0), so |off|^2 = radius^2 and disc = +0
            ray.org = V(0.f, 0.f, 0.f), ray.dir = V(0.f, 0.f, -1.f);
            c = V(radius, 0.f, -rng.uniform(1.f, 8.f));
        }
        const rt::SphereData s{{c.x, c.y, c.z}, radius};
        const rt::StagedSphere staged_s{c.x, c.y, c.z, radius * radius};
        rt::Hit<float> want, got;
        if (rng.chance(0.3)) want.t = got.t = rng.uniform(0.5f, 10.f), want.prim = got.prim = 3;
        const bool found = rt::intersect<float, rt::IdOrder::rising>(s, 40, ray, want, true);
        const auto staged = T::staged_ray(ray);
        float h = 0.f, miss = 0.f;
        if (T::meet<float>(staged_s, staged, true, h, miss)) T::finish<float, rt::IdOrder::rising>(h, miss, 40, staged, got, true);
        CAPTURE(k, ray.org.x, ray.org.y, ray.org.z, c.x, c.y, c.z, radius);
        CHECK(rt::test::bits(got.t) == rt::test::bits(want.t));
        CHECK(got.prim == want.prim);
        hits += found;
    }
    CHECK(hits > 1000);
}

TEST_CASE("the triangle test's two stages give solve_watertight's lanes after t_min and their t", "[kern][stages]") {
    using T = rt::KindTests<rt::TriangleKind>;
    Rng rng(6104);
    int valid = 0;
    for (int k = 0; k < 2000; ++k) {
        rt::Ray<float> ray;
        const rt::TriangleData tri = random_ray_and_triangle(rng, ray);
        rt::TriangleRay<float> r = rt::prepare_triangle_ray(ray);
        const rt::Watertight<float> whole = rt::solve_watertight(tri, r);
        ray.t_min = rng.chance(0.2) ? rng.uniform(0.f, 3.f) : 0.f;
        r.t_min = ray.t_min;
        float t = 0.f;
        const bool staged = T::second<float>(T::first<float>(tri, r, true), r, t);
        CAPTURE(k);
        REQUIRE((whole.valid && whole.t > ray.t_min) == staged);
        if (staged) {
            CHECK(rt::test::bits(whole.t) == rt::test::bits(t));
            ++valid;
        }
    }
    CHECK(valid > 300);
}

TEST_CASE("zero_or_nan holds for +0, -0 and NaN only, and for a product of three wherever a factor is 0",
          "[kern][zero]") {
    const float nan = std::numeric_limits<float>::quiet_NaN(), big = std::numeric_limits<float>::max();
    CHECK(rt::simd::zero_or_nan(0.f));
    CHECK(rt::simd::zero_or_nan(-0.f));
    CHECK(rt::simd::zero_or_nan(nan));
    CHECK_FALSE(rt::simd::zero_or_nan(1e-45f));  // the least denormal is not 0
    CHECK_FALSE(rt::simd::zero_or_nan(-1.f));
    CHECK_FALSE(rt::simd::zero_or_nan(inf));
    CHECK_FALSE(rt::simd::zero_or_nan(-inf));
    // The watertight test's filter (geometry/triangle.h): (u v) w for every triple of these
    // values is 0 or NaN whenever one factor is +0 or -0 (0 x inf and 0 x NaN are NaN).
    const float values[] = {0.f, -0.f, 1e-30f, -2.f, 3.f, big, -big, inf, -inf, nan};
    int zero_triples = 0;
    for (float u : values)
        for (float v : values)
            for (float w : values) {
                if (!(u == 0.f || v == 0.f || w == 0.f)) continue;
                CAPTURE(u, v, w);
                CHECK(rt::simd::zero_or_nan(u * v * w));
                ++zero_triples;
            }
    CHECK(zero_triples == 1000 - 8 * 8 * 8);
    // Without a zero factor it holds only where the product underflows or is NaN:
    CHECK_FALSE(rt::simd::zero_or_nan(1e-30f * -2.f * 3.f));
    CHECK(rt::simd::zero_or_nan(1e-30f * 1e-30f * 3.f));  // underflows: a false alarm, compared exactly after
    CHECK(rt::simd::zero_or_nan(inf * -2.f * nan));
}

TEST_CASE("the triangle's kept stage: scaled t and det of a known hit, NaN where it misses", "[kern][stages]") {
    using T = rt::KindTests<rt::TriangleKind>;
    rt::Ray<float> ray;
    ray.org = V(0.f, 0.f, 0.f);
    ray.dir = V(0.f, 0.f, 1.f);
    ray.t_min = 0.f;
    const rt::TriangleRay<float> r = rt::prepare_triangle_ray(ray);
    // Along +z: kz = z, no shear. a, b, c in the plane z = 2 around the axis, so that
    // u = cx by - cy bx = 0 (-1) - 1 (1) = -1, v = ax cy - ay cx = (-1) 1 - (-1) 0 = -1,
    // w = bx ay - by ax = 1 (-1) - (-1)(-1) = -2: all <= 0, inside; det = u + v + w = -4;
    // scaled t = (u + v + w) 2 = -8; t = -8 / -4 = 2.
    const rt::TriangleData hit{{-1.f, -1.f, 2.f}, {1.f, -1.f, 2.f}, {0.f, 1.f, 2.f}};
    alignas(64) float row[2] = {};
    REQUIRE(T::first_kept<float>(hit, r, true, row));
    CHECK(row[0] == -8.f);
    CHECK(row[1] == -4.f);
    float t = 0.f;
    CHECK(T::second_kept<float>(row, r, t));
    CHECK(t == 2.f);
    // The same triangle moved off the axis: outside its edges, so the scaled t kept is NaN and
    // the second stage finds no hit whatever t_min is.
    const rt::TriangleData miss{{4.f, 4.f, 2.f}, {6.f, 4.f, 2.f}, {5.f, 6.f, 2.f}};
    CHECK_FALSE(T::first_kept<float>(miss, r, true, row));
    CHECK(std::isnan(row[0]));
    rt::TriangleRay<float> below = r;
    below.t_min = -inf;
    CHECK_FALSE(T::second_kept<float>(row, below, t));
}

TEST_CASE("the watertight first stage by reference: scaled t and det of a known hit", "[kern][stages]") {
    // The triangle of the kept stage's test, relative to the origin, unsheared (sx = sy = 0,
    // sz = 1): u = cx by - cy bx = 0 (-1) - 1 (1) = -1, v = ax cy - ay cx = (-1) 1 - (-1) 0 = -1,
    // w = bx ay - by ax = 1 (-1) - (-1)(-1) = -2: inside; det = -4; scaled t = (u + v + w) 2 = -8.
    const V a(-1.f, -1.f, 2.f), b(1.f, -1.f, 2.f), c(0.f, 1.f, 2.f);
    float t_scaled = 0.f, det = 0.f;
    CHECK(rt::watertight_stage<float>(a, b, c, 0.f, 0.f, 1.f, true, t_scaled, det));
    CHECK(t_scaled == -8.f);
    CHECK(det == -4.f);
    // Sheared by sx = 0.5: ax = -1 - 0.5 (2) = -2, bx = 0, cx = -1 (y unchanged):
    // u = cx by - cy bx = (-1)(-1) - 0 = 1, v = ax cy - ay cx = -2 - 1 = -3, w = bx ay - by ax = 0 - 2 = -2:
    // mixed signs, outside; det = -4 and scaled t = (1 - 3 - 2) 2 = -8 all the same.
    CHECK_FALSE(rt::watertight_stage<float>(a, b, c, 0.5f, 0.f, 1.f, true, t_scaled, det));
    CHECK(t_scaled == -8.f);
    CHECK(det == -4.f);
}

TEST_CASE("the watertight first stage by reference gives the struct form's bits, both preparations",
          "[kern][stages]") {
    using T = rt::KindTests<rt::TriangleKind>;
    Rng rng(7203);
    int valid = 0;
    for (int k = 0; k < 2000; ++k) {
        rt::Ray<float> ray;
        const rt::TriangleData tri = random_ray_and_triangle(rng, ray);
        const rt::TriangleRay<float> r = rt::prepare_triangle_ray(ray);
        const T::Stage<float> s = T::first<float>(tri, r, true);
        float t_scaled = 0.f, det = 0.f;
        const bool v = T::first_values<float>(tri, r, true, t_scaled, det);
        CAPTURE(k);
        CHECK(v == s.valid);
        CHECK(rt::test::bits(t_scaled) == rt::test::bits(s.t_scaled));
        CHECK(rt::test::bits(det) == rt::test::bits(s.det));
        T::scan(r, [&](const auto& p) {
            if constexpr (!std::is_same_v<std::decay_t<decltype(p)>, rt::TriangleRay<float>>) {
                float ta = 0.f, da = 0.f;
                CHECK(T::first_values<float>(tri, p, true, ta, da) == s.valid);
                CHECK(rt::test::bits(ta) == rt::test::bits(s.t_scaled));
                CHECK(rt::test::bits(da) == rt::test::bits(s.det));
            }
        });
        valid += int(v);
    }
    CHECK(valid > 300);
}

TEST_CASE("the list scan's vertices relative to the origin as v + (-o) have the bits of v - o with signed zeros",
          "[kern][stages]") {
    // IEEE 754 defines v - o as v + (-o): the same rounding, and the same zero (v == o gives +0
    // either way; -0 - +0 = -0 + -0 = -0, -0 - -0 = -0 + +0 = +0).
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float values[] = {0.f, -0.f, 1.f, -1.f, 1e-45f, -1e-45f, 3.5f, 1e30f, -1e30f, 3.4e38f, -3.4e38f, inf, -inf};
    for (float v : values)
        for (float o : values) {
            if (std::isnan(v - o)) continue;  // inf - inf: NaN either way, which no t_min test keeps
            CAPTURE(v, o);
            CHECK(rt::test::bits(v + -o) == rt::test::bits(v - o));
        }
    CHECK(rt::test::bits(0.f + -0.f) == rt::test::bits(0.f));    // v == o: +0
    CHECK(rt::test::bits(-0.f + -0.f) == rt::test::bits(-0.f));  // -0 - +0 = -0
    CHECK(std::isnan(nan + -1.f));
    CHECK(std::isnan(inf + -inf));
    // A triangle with vertices on the origin's coordinates (+0 and -0 against an origin of +0 and
    // -0): the uniform packet's first stage (AxesRay, origin negated once) gives the bits of the
    // per-lane form. Ray along -z from (0, -0, 0): kz = z, swapped (d.z < 0), kx = y, ky = x.
    using T = rt::KindTests<rt::TriangleKind>;
    rt::Ray<float> ray;
    ray.org = V(0.f, -0.f, 0.f);
    ray.dir = V(0.f, 0.f, -1.f);
    ray.t_min = 0.f;
    const rt::TriangleRay<float> r = rt::prepare_triangle_ray(ray);
    REQUIRE(r.uniform);
    CHECK(r.kz == 2);
    const rt::TriangleData tris[] = {
        {{-0.f, 0.f, -2.f}, {1.f, -0.f, -2.f}, {0.f, 1.f, -2.f}},   // a vertex on the ray: a corner hit, t = 2
        {{0.f, -0.f, -0.f}, {1.f, 0.f, 0.f}, {-0.f, 1.f, -0.f}},    // in the origin's plane: t = 0
        {{-1.f, -1.f, -3.f}, {1.f, -1.f, -3.f}, {-0.f, 1.f, -3.f}}, // around the ray: t = 3
    };
    int seen = 0;
    for (const rt::TriangleData& tri : tris) {
        float t_scaled = 0.f, det = 0.f;
        const bool v = T::first_values<float>(tri, r, true, t_scaled, det);
        T::scan(r, [&](const auto& p) {
            if constexpr (!std::is_same_v<std::decay_t<decltype(p)>, rt::TriangleRay<float>>) {
                float ta = 0.f, da = 0.f;
                CHECK(T::first_values<float>(tri, p, true, ta, da) == v);
                CHECK(rt::test::bits(ta) == rt::test::bits(t_scaled));
                CHECK(rt::test::bits(da) == rt::test::bits(det));
                ++seen;
            }
        });
    }
    CHECK(seen == 3);
    // The corner hit and the enclosing triangle by hand (t = t_scaled / det):
    float t_scaled = 0.f, det = 0.f;
    REQUIRE(T::first_values<float>(tris[0], r, true, t_scaled, det));
    CHECK(t_scaled / det == 2.f);
    REQUIRE(T::first_values<float>(tris[2], r, true, t_scaled, det));
    CHECK(t_scaled / det == 3.f);
}

TEST_CASE("the triangle's kept stages give the lanes and t of its two stages", "[kern][stages]") {
    using T = rt::KindTests<rt::TriangleKind>;
    Rng rng(7101);
    int valid = 0;
    for (int k = 0; k < 2000; ++k) {
        rt::Ray<float> ray;
        ray.org = rng.in_box(4.f);
        ray.dir = rng.unit();
        ray.t_min = rng.chance(0.2) ? rng.uniform(0.f, 3.f) : 0.f;
        const rt::TriangleData tri = random_triangle(rng, ray.org + ray.dir * rng.uniform(0.5f, 4.f));
        const rt::TriangleRay<float> r = rt::prepare_triangle_ray(ray);
        const T::Stage<float> stage = T::first<float>(tri, r, true);
        float t_staged = 0.f, t_kept = 0.f;
        const bool staged = T::second<float>(stage, r, t_staged);
        alignas(64) float row[2] = {};
        const bool met = T::first_kept<float>(tri, r, true, row);
        const bool kept = T::second_kept<float>(row, r, t_kept);
        CAPTURE(k);
        CHECK(met == stage.valid);
        REQUIRE(kept == staged);
        if (kept) {
            CHECK(rt::test::bits(t_kept) == rt::test::bits(t_staged));
            ++valid;
        }
    }
    CHECK(valid > 300);
}

/// The closest hit of `ray` over the list one primitive at a time in id order by `intersect`
/// (early exit and all), after an earlier hit (t0, id0).
template <class K>
rt::Hit<float> one_at_a_time(const typename K::Arrays& arrays, const rt::Ray<float>& ray, float t0, std::int32_t id0) {
    rt::Hit<float> hit;
    hit.t = t0;
    hit.prim = id0;
    const auto prepared = rt::KindTests<K>::packet(ray);
    for (std::size_t i = 0; i < K::size(arrays); ++i)
        (void)rt::intersect(rt::KindTests<K>::at(arrays, i), std::int32_t(i) + 1000, prepared, hit, true);
    return hit;
}

/// closest_in_list (for triangles the filtered scan, geometry/list_scan.h)
/// against one_at_a_time for every list length 0 .. 9 (the two records' odd tails), 31, 32, 33
/// (filter_block = 32: one block short of full, full, one more), 64 and 100.
template <class K, class Add, class Aim>
void check_scan_lengths(Rng& rng, Add&& add, Aim&& aim) {
    int hits = 0, rays = 0;
    static_assert(rt::filter_block == 32);
    const int counts[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 31, 32, 33, 64, 100};
    for (const int count : counts) {
        typename K::Arrays arrays;
        for (int i = 0; i < count; ++i) add(arrays, i);
        for (int k = 0; k < 300; ++k) {
            rt::Ray<float> ray;
            ray.org = rng.in_box(6.f) + V(0.f, 0.f, 10.f);
            ray.dir = count > 0 && !rng.chance(0.1) ? rt::normalize(aim(arrays, rng.integer(0, count - 1)) - ray.org)
                                                   : rng.unit();
            ray.t_min = 0.f;
            const bool earlier = rng.chance(0.15);
            const float t0 = earlier ? rng.uniform(5.f, 15.f) : inf;
            const std::int32_t id0 = earlier ? rng.integer(0, 999) : rt::no_hit;
            const rt::Hit<float> want = one_at_a_time<K>(arrays, ray, t0, id0);
            rt::Hit<float> got;
            got.t = t0;
            got.prim = id0;
            rt::closest_in_list<K>(arrays, 1000, rt::KindTests<K>::packet(ray), got, true);
            CAPTURE(count, k);
            CHECK(rt::test::bits(got.t) == rt::test::bits(want.t));
            CHECK(got.prim == want.prim);
            hits += want.prim >= 1000;
            ++rays;
        }
    }
    CHECK(rays == 15 * 300);
    CHECK(hits > 1500);
}

TEST_CASE("the sphere scan gives the hit of one test at a time for every list length", "[kern][scan]") {
    Rng rng(6105);
    check_scan_lengths<rt::SphereKind>(
        rng,
        [&](rt::Spheres& s, int i) {
            const bool copy = i >= 3 && i % 3 == 0;  // exact ties: the lower id must win
            const std::size_t j = copy ? std::size_t(rng.integer(0, i - 1)) : 0;
            const V c = copy ? V(s.cx[j], s.cy[j], s.cz[j]) : rng.in_box(3.f);
            const float r = copy ? s.radius[j] : rng.uniform(0.3f, 1.2f);
            s.add(c.x, c.y, c.z, r, 0);
        },
        [&](const rt::Spheres& s, int k) {
            const auto j = std::size_t(k);
            return V(s.cx[j], s.cy[j], s.cz[j]) + rng.unit() * (s.radius[j] * rng.uniform(0.f, 1.1f));
        });
}

TEST_CASE("the filtered triangle scan gives the hit of one test at a time for every list length", "[kern][scan]") {
    Rng rng(6106);
    check_scan_lengths<rt::TriangleKind>(
        rng,
        [&](rt::Triangles& t, int i) {
            const bool copy = i >= 3 && i % 3 == 0;  // exact ties: the lower id must win
            const std::size_t j = copy ? std::size_t(rng.integer(0, i - 1)) : 0;
            const rt::TriangleData d = copy ? rt::triangle_at(t, j) : random_triangle(rng, rng.in_box(3.f));
            t.ax.push_back(d.a.x), t.ay.push_back(d.a.y), t.az.push_back(d.a.z);
            t.bx.push_back(d.b.x), t.by.push_back(d.b.y), t.bz.push_back(d.b.z);
            t.cx.push_back(d.c.x), t.cy.push_back(d.c.y), t.cz.push_back(d.c.z);
            t.nx.push_back(0), t.ny.push_back(0), t.nz.push_back(1), t.material.push_back(0);
        },
        [&](const rt::Triangles& t, int k) {
            const rt::TriangleData d = rt::triangle_at(t, std::size_t(k));
            const float beta = rng.uniform(-0.1f, 1.1f), gamma = rng.uniform(-0.1f, 1.1f - beta);
            return V(d.a) + (V(d.b) - V(d.a)) * beta + (V(d.c) - V(d.a)) * gamma;
        });
}

}  // namespace
