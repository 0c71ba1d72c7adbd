// Known-answer tests of every formula at width 1: ray-sphere, Cramer ray-triangle, Blinn-Phong, mirror, Snell/TIR, Schlick, Beer, exp/pow, samplers, camera.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/math.h"
#include "core/rng.h"
#include "geometry/sphere.h"
#include "geometry/triangle.h"
#include "render/scene_data.h"
#include "shading/blinn_phong.h"
#include "shading/dielectric.h"
#include "shading/mirror.h"
#include "test_util.h"

namespace {

using rt::test::bits;
using rt::test::ulp_distance;
using V = rt::Vec3<float>;

constexpr float inf = std::numeric_limits<float>::infinity();
constexpr double pi = 3.14159265358979323846;

rt::Ray<float> make_ray(V org, V dir, float t_min = 0.f) {
    rt::Ray<float> r;
    r.org = org;
    r.dir = dir;
    r.t_min = t_min;
    return r;
}

/// A fresh closest hit: t = +inf, prim = no_hit.
rt::Hit<float> no_hit_yet() { return rt::Hit<float>{}; }

double to_radians(double degrees) { return degrees * pi / 180.0; }

}  // namespace

// ---- ray-sphere (FoCG 4.4.1) ---------------------------------------------------------------

TEST_CASE("ray-sphere: from outside the hit is at distance minus radius", "[formula]") {
    // e = 0, d = +z, c = (0,0,5), r = 1: oc = c - e = (0,0,5), h = d.oc = 5,
    // disc = h^2 - (oc.oc - r^2) = 25 - 24 = 1, near root t = h - 1 = 4 = |c - e| - r.
    rt::Hit<float> hit = no_hit_yet();
    const bool got = rt::intersect<float>(rt::SphereData{{0, 0, 5}, 1.f}, 7, make_ray({0, 0, 0}, {0, 0, 1}), hit, true);
    CHECK(got);
    CHECK(hit.t == 4.f);
    CHECK(hit.prim == 7);

    // Off-axis: e = (1,2,3), d = (0.6, 0.8, 0) (a 3-4-5 direction), c = e + 10 d = (7,10,3), r = 2.5:
    // the centre is 10 away along the ray, so t = 10 - 2.5 = 7.5.
    rt::Hit<float> hit2 = no_hit_yet();
    CHECK(rt::intersect<float>(rt::SphereData{{7, 10, 3}, 2.5f}, 0, make_ray({1, 2, 3}, {0.6f, 0.8f, 0}), hit2, true));
    CHECK(hit2.t == Approx(7.5f).epsilon(1e-6));
}

TEST_CASE("ray-sphere: from inside the hit is the far root", "[formula]") {
    // e = (0,0,4) inside c = (0,0,5), r = 2 (spans z in [3,7]); d = +z: oc = (0,0,1), h = 1,
    // disc = 1 - (1 - 4) = 4, roots h -+ 2 = -1, 3; the near one is behind, so t = 3 (z = 7).
    rt::Hit<float> hit = no_hit_yet();
    CHECK(rt::intersect<float>(rt::SphereData{{0, 0, 5}, 2.f}, 0, make_ray({0, 0, 4}, {0, 0, 1}), hit, true));
    CHECK(hit.t == 3.f);

    // From the centre: oc = 0, h = 0, disc = r^2 = 4, roots -2, 2: t = r = 2 whatever the direction.
    rt::Hit<float> hit2 = no_hit_yet();
    CHECK(rt::intersect<float>(rt::SphereData{{0, 0, 5}, 2.f}, 0, make_ray({0, 0, 5}, {0, -1, 0}), hit2, true));
    CHECK(hit2.t == 2.f);
}

TEST_CASE("ray-sphere: a sphere behind the ray is missed", "[formula]") {
    // e = (0,0,10), d = +z, c = (0,0,5), r = 1: h = -5, disc = 25 - 24 = 1, roots -6 and -4:
    // both behind (t <= t_min = 0), so no hit and the Hit is untouched.
    rt::Hit<float> hit = no_hit_yet();
    CHECK_FALSE(rt::intersect<float>(rt::SphereData{{0, 0, 5}, 1.f}, 0, make_ray({0, 0, 10}, {0, 0, 1}), hit, true));
    CHECK(hit.t == inf);
    CHECK(hit.prim == rt::no_hit);
    // And a ray pointing away from the side: e = (3,0,0), d = +x, roots -4 and -2.
    CHECK_FALSE(rt::intersect<float>(rt::SphereData{{0, 0, 0}, 1.f}, 0, make_ray({3, 0, 0}, {1, 0, 0}), hit, true));
    CHECK(hit.prim == rt::no_hit);
}

TEST_CASE("ray-sphere: tangent rays touch, rays passing just outside miss", "[formula]") {
    // e = (1,0,0), d = +z, c = (0,0,5), r = 1: oc = (-1,0,5), h = 5, disc = 25 - (26 - 1) = 0:
    // the double root t = h = 5 touches the sphere at (1,0,5). disc >= 0 counts as a hit.
    rt::Hit<float> hit = no_hit_yet();
    CHECK(rt::intersect<float>(rt::SphereData{{0, 0, 5}, 1.f}, 0, make_ray({1, 0, 0}, {0, 0, 1}), hit, true));
    CHECK(hit.t == 5.f);
    // e = (1.0001,0,0): disc = 25 - (1.0001^2 + 25 - 1) = -0.0002 < 0: a miss.
    rt::Hit<float> hit2 = no_hit_yet();
    CHECK_FALSE(rt::intersect<float>(rt::SphereData{{0, 0, 5}, 1.f}, 0, make_ray({1.0001f, 0, 0}, {0, 0, 1}), hit2, true));
    CHECK(hit2.prim == rt::no_hit);
    // e = (0.9999,0,0) grazes inside the silhouette: disc = 0.0002 > 0, t = 5 - sqrt(0.0002) = 4.98586.
    rt::Hit<float> hit3 = no_hit_yet();
    CHECK(rt::intersect<float>(rt::SphereData{{0, 0, 5}, 1.f}, 0, make_ray({0.9999f, 0, 0}, {0, 0, 1}), hit3, true));
    CHECK(hit3.t == Approx(5.0 - std::sqrt(1.0 - 0.9999 * 0.9999)).epsilon(1e-5));
}

TEST_CASE("ray-sphere: t_min is respected and the interval (t_min, hit.t) is open", "[formula]") {
    const rt::SphereData s{{0, 0, 5}, 1.f};  // roots 4 and 6 for the ray from 0 along +z
    const V e{0, 0, 0}, d{0, 0, 1};
    rt::Hit<float> hit = no_hit_yet();
    // t_min = 4.5: the near root 4 is excluded, the far root 6 is taken.
    CHECK(rt::intersect<float>(s, 0, make_ray(e, d, 4.5f), hit, true));
    CHECK(hit.t == 6.f);
    // t_min = 4 exactly: near > t_min fails (open interval), so again the far root 6.
    hit = no_hit_yet();
    CHECK(rt::intersect<float>(s, 0, make_ray(e, d, 4.f), hit, true));
    CHECK(hit.t == 6.f);
    // t_min = 6 and beyond: both roots excluded.
    hit = no_hit_yet();
    CHECK_FALSE(rt::intersect<float>(s, 0, make_ray(e, d, 6.f), hit, true));
    CHECK_FALSE(rt::intersect<float>(s, 0, make_ray(e, d, 7.f), hit, true));
    // A closer hit already found (hit.t = 3) wins over t = 4.
    hit.t = 3.f;
    hit.prim = 9;
    CHECK_FALSE(rt::intersect<float>(s, 0, make_ray(e, d), hit, true));
    CHECK(hit.t == 3.f);
    CHECK(hit.prim == 9);
    // An inactive lane is never updated.
    hit = no_hit_yet();
    CHECK_FALSE(rt::intersect<float>(s, 0, make_ray(e, d), hit, false));
    CHECK(hit.prim == rt::no_hit);
}

TEST_CASE("ties between equal hit distances go to the lower primitive id", "[formula]") {
    // closer(hit, t, prim) = t < hit.t || (t == hit.t && prim < hit.prim).
    rt::Hit<float> hit;
    hit.t = 2.f;
    hit.prim = 5;
    CHECK(rt::closer(hit, 1.9f, 9));   // nearer: id irrelevant
    CHECK(rt::closer(hit, 2.f, 4));    // as near, lower id
    CHECK_FALSE(rt::closer(hit, 2.f, 5));  // the same primitive again
    CHECK_FALSE(rt::closer(hit, 2.f, 6));  // as near, higher id
    CHECK_FALSE(rt::closer(hit, 2.1f, 0)); // farther: id irrelevant
    // With nothing hit yet (prim = -1, t = t_max), a candidate exactly at t_max is rejected.
    const rt::Hit<float> none = no_hit_yet();
    CHECK_FALSE(rt::closer(none, inf, 0));
    CHECK(rt::closer(none, 1e30f, 0));
    rt::Hit<float> at4;
    at4.t = 4.f;  // t_max = 4, prim = no_hit
    CHECK_FALSE(rt::closer(at4, 4.f, 0));

    // Through intersect: a sphere at t = 4 against a hit at t = 4 held by prim 5.
    const rt::SphereData s{{0, 0, 5}, 1.f};
    const rt::Ray<float> r = make_ray({0, 0, 0}, {0, 0, 1});
    rt::Hit<float> h;
    h.t = 4.f;
    h.prim = 5;
    CHECK(rt::intersect<float>(s, 3, r, h, true));  // id 3 < 5: takes over
    CHECK(h.prim == 3);
    CHECK(h.t == 4.f);
    CHECK_FALSE(rt::intersect<float>(s, 7, r, h, true));  // id 7 > 3: keeps 3
    CHECK(h.prim == 3);
    // Visiting order does not matter: two identical spheres, ids 1 and 0, either order -> 0.
    for (const auto& order : {std::pair{0, 1}, std::pair{1, 0}}) {
        rt::Hit<float> hh = no_hit_yet();
        (void)rt::intersect<float>(s, order.first, r, hh, true);
        (void)rt::intersect<float>(s, order.second, r, hh, true);
        CHECK(hh.prim == 0);
    }
}

TEST_CASE("sphere normal is normalize(p - centre)", "[formula]") {
    // p = (0,0,4) on the sphere c = (0,0,5), r = 1: n = (0,0,-1); p = (3,4,0) on r = 5 at 0: (0.6,0.8,0).
    const V n = rt::sphere_normal<float>(V(0, 0, 5), V(0, 0, 4));
    CHECK((n.x == 0.f && n.y == 0.f && n.z == -1.f));
    const V m = rt::sphere_normal<float>(V(0, 0, 0), V(3, 4, 0));
    CHECK(m.x == Approx(0.6f));
    CHECK(m.y == Approx(0.8f));
    CHECK(m.z == 0.f);
}

// ---- ray-triangle by Cramer's rule (FoCG 4.4.2) --------------------------------------------

namespace {
// The unit right triangle in the plane z = 0: a = 0, b = +x, c = +y. A ray from (x, y, 1) along
// -z meets the plane at p = (x, y, 0) = a + beta (b - a) + gamma (c - a): beta = x, gamma = y, t = 1.
// Cramer's entries: a..c = a - b = (-1,0,0), d..f = a - c = (0,-1,0), g..i = d = (0,0,-1),
// j..l = a - e = (-x,-y,-1); M = a(ei - hf) + ... = -1 * 1 = -1, beta = (j (ei - hf)) / M = x,
// gamma = (i (ak - jb)) / M = (-1)(y) / -1 = y, t = -(e (jc - al)) / M = -((-1)(-1)) / -1 = 1, all exact.
const rt::TriangleData unit_tri{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};

rt::Ray<float> down_at(float x, float y) { return make_ray({x, y, 1}, {0, 0, -1}); }
}  // namespace

TEST_CASE("ray-triangle: a hit inside gives t and the barycentrics", "[formula]") {
    const rt::Cramer<float> s = rt::solve_cramer<float>(unit_tri, down_at(0.25f, 0.5f));
    CHECK(s.valid);
    CHECK(s.beta == 0.25f);
    CHECK(s.gamma == 0.5f);
    CHECK(s.t == 1.f);
    rt::Hit<float> hit = no_hit_yet();
    CHECK(rt::intersect<float>(unit_tri, 4, down_at(0.25f, 0.5f), hit, true));
    CHECK(hit.t == 1.f);
    CHECK(hit.prim == 4);

    // Centroid of a general triangle a = (-1,-1,-3), b = (1,-1,-3), c = (0,1,-3), ray from the
    // origin along -z: p = (0,0,-3), t = 3; p - a = (1,1,0) = beta (2,0,0) + gamma (1,2,0) gives
    // gamma = 1/2, beta = (1 - 1/2) / 2 = 1/4.
    const rt::TriangleData tri{{-1, -1, -3}, {1, -1, -3}, {0, 1, -3}};
    const rt::Cramer<float> g = rt::solve_cramer<float>(tri, make_ray({0, 0, 0}, {0, 0, -1}));
    CHECK(g.valid);
    CHECK(g.t == Approx(3.f).epsilon(1e-6));
    CHECK(g.beta == Approx(0.25f).epsilon(1e-6));
    CHECK(g.gamma == Approx(0.5f).epsilon(1e-6));

    // Barycentric centre of the unit triangle: beta = gamma = 1/3 (to float rounding).
    const rt::Cramer<float> c = rt::solve_cramer<float>(unit_tri, down_at(1.f / 3.f, 1.f / 3.f));
    CHECK(c.valid);
    CHECK(c.beta == 1.f / 3.f);
    CHECK(c.gamma == 1.f / 3.f);
}

TEST_CASE("ray-triangle: misses just outside each edge", "[formula]") {
    // Edge ac (beta = 0): x = -0.01 gives beta < 0.
    CHECK_FALSE(rt::solve_cramer<float>(unit_tri, down_at(-0.01f, 0.5f)).valid);
    // Edge ab (gamma = 0): y = -0.01 gives gamma < 0.
    CHECK_FALSE(rt::solve_cramer<float>(unit_tri, down_at(0.5f, -0.01f)).valid);
    // Edge bc (beta + gamma = 1): x = y = 0.505 gives 1.01 > 1.
    CHECK_FALSE(rt::solve_cramer<float>(unit_tri, down_at(0.505f, 0.505f)).valid);
    // Far outside beyond each vertex.
    CHECK_FALSE(rt::solve_cramer<float>(unit_tri, down_at(2.f, 0.f)).valid);
    CHECK_FALSE(rt::solve_cramer<float>(unit_tri, down_at(-1.f, -1.f)).valid);
    rt::Hit<float> hit = no_hit_yet();
    CHECK_FALSE(rt::intersect<float>(unit_tri, 0, down_at(-0.01f, 0.5f), hit, true));
    CHECK(hit.prim == rt::no_hit);
}

TEST_CASE("ray-triangle: edges and vertices belong to the triangle", "[formula]") {
    // On edge ac: beta = 0; on ab: gamma = 0; on bc: beta + gamma = 0.5 + 0.5 = 1 exactly.
    for (const auto& [x, y] : {std::pair{0.f, 0.5f}, std::pair{0.5f, 0.f}, std::pair{0.5f, 0.5f},
                               std::pair{0.25f, 0.75f}}) {
        CAPTURE(x, y);
        const rt::Cramer<float> s = rt::solve_cramer<float>(unit_tri, down_at(x, y));
        CHECK(s.valid);
        CHECK(s.beta == x);
        CHECK(s.gamma == y);
        rt::Hit<float> hit = no_hit_yet();
        CHECK(rt::intersect<float>(unit_tri, 0, down_at(x, y), hit, true));
        CHECK(hit.t == 1.f);
    }
    // Vertices a (0,0): beta = gamma = 0; b (1,0): beta = 1; c (0,1): gamma = 1.
    for (const auto& [x, y] : {std::pair{0.f, 0.f}, std::pair{1.f, 0.f}, std::pair{0.f, 1.f}}) {
        CAPTURE(x, y);
        const rt::Cramer<float> s = rt::solve_cramer<float>(unit_tri, down_at(x, y));
        CHECK(s.valid);
        CHECK(s.beta == x);
        CHECK(s.gamma == y);
    }
}

TEST_CASE("ray-triangle: a ray parallel to the plane misses", "[formula]") {
    // d = +x, in a plane parallel to z = 0: g = 1, h = i = 0, so ei - hf = 0, gf - di = 0,
    // dh - eg = 1, and M = a*0 + b*0 + c*1 = 0 (c = a.z - b.z = 0): M = 0 is a miss.
    const rt::Cramer<float> above = rt::solve_cramer<float>(unit_tri, make_ray({-1, 0.25f, 1}, {1, 0, 0}));
    CHECK_FALSE(above.valid);
    // Even inside the plane itself (it would slide along the triangle): still M = 0.
    const rt::Cramer<float> in_plane = rt::solve_cramer<float>(unit_tri, make_ray({-1, 0.25f, 0}, {1, 0, 0}));
    CHECK_FALSE(in_plane.valid);
    rt::Hit<float> hit = no_hit_yet();
    CHECK_FALSE(rt::intersect<float>(unit_tri, 0, make_ray({-1, 0.25f, 0}, {1, 0, 0}), hit, true));
    CHECK(hit.prim == rt::no_hit);
}

TEST_CASE("ray-triangle: a triangle behind the ray, and t_min", "[formula]") {
    // From (0.25, 0.25, -1) along -z the plane z = 0 is at t = -1: behind.
    const rt::Ray<float> away = make_ray({0.25f, 0.25f, -1}, {0, 0, -1});
    const rt::Cramer<float> s = rt::solve_cramer<float>(unit_tri, away);
    CHECK(s.t == -1.f);
    rt::Hit<float> hit = no_hit_yet();
    CHECK_FALSE(rt::intersect<float>(unit_tri, 0, away, hit, true));
    // In front at t = 1, but t_min = 1 (open) and t_min = 2 exclude it; t_min = 0.5 keeps it.
    CHECK_FALSE(rt::intersect<float>(unit_tri, 0, make_ray({0.25f, 0.25f, 1}, {0, 0, -1}, 1.f), hit, true));
    CHECK_FALSE(rt::intersect<float>(unit_tri, 0, make_ray({0.25f, 0.25f, 1}, {0, 0, -1}, 2.f), hit, true));
    CHECK(rt::intersect<float>(unit_tri, 0, make_ray({0.25f, 0.25f, 1}, {0, 0, -1}, 0.5f), hit, true));
    CHECK(hit.t == 1.f);
    // Both faces hit: from below (z = -1 going +z) t = 1 too (no back-face culling).
    rt::Hit<float> below = no_hit_yet();
    CHECK(rt::intersect<float>(unit_tri, 0, make_ray({0.25f, 0.25f, -1}, {0, 0, 1}), below, true));
    CHECK(below.t == 1.f);
}

// ---- Blinn-Phong (FoCG 4.5.2) ---------------------------------------------------------------

TEST_CASE("Blinn-Phong at chosen angles", "[formula]") {
    const V n{0, 0, 1};
    const float s60 = float(std::sin(to_radians(60))), c60 = 0.5f;
    SECTION("light at 60 degrees, viewer along the normal") {
        // l = (sin 60, 0, cos 60): n.l = 0.5. v = -d = n, h = normalize(l + v) = normalize(0.866, 0, 1.5)
        // = (0.5, 0, 0.866) (|l + v| = sqrt(3)): n.h = cos 30 = 0.8660254, (n.h)^10 = 0.75^5 = 0.2373046875.
        // kd = (0.5, 0.25, 1), ks = (0.25, 0.5, 0), I = 2:
        //   r = 0.5*2*0.5 + 0.25*2*0.2373046875 = 0.61865234375
        //   g = 0.25*2*0.5 + 0.5*2*0.2373046875 = 0.4873046875
        //   b = 1*2*0.5 + 0 = 1
        const V c = rt::blinn_phong<float>(n, V(s60, 0, c60), V(0, 0, -1), V(0.5f, 0.25f, 1.f), V(0.25f, 0.5f, 0.f),
                                           10.f, V(2, 2, 2));
        CHECK(c.x == Approx(0.61865234375).epsilon(1e-6));
        CHECK(c.y == Approx(0.4873046875).epsilon(1e-6));
        CHECK(c.z == Approx(1.0).epsilon(1e-6));
    }
    SECTION("light overhead, viewer at 60 degrees") {
        // l = n: n.l = 1. v = (sin 60, 0, cos 60), h = (0.5, 0, 0.866) as above, (n.h)^2 = 0.75.
        // kd = ks = I = 1: 1*1 + 1*0.75 = 1.75.
        const V c = rt::blinn_phong<float>(n, n, V(-s60, 0, -c60), V(1, 1, 1), V(1, 1, 1), 2.f, V(1, 1, 1));
        CHECK(c.x == Approx(1.75).epsilon(1e-6));
    }
    SECTION("mirror configuration: h = n, so the highlight is ks I at any shininess") {
        // l = (sin 45, 0, cos 45), v = (-sin 45, 0, cos 45): l + v = (0, 0, 1.414), h = n exactly,
        // (n.h)^100 = 1; n.l = cos 45 = 0.70710678. kd = 0.2, ks = 0.5, I = 1: 0.141421356 + 0.5.
        const float s45 = float(std::sin(to_radians(45)));
        const V c = rt::blinn_phong<float>(n, V(s45, 0, s45), V(s45, 0, -s45), V(0.2f, 0.2f, 0.2f),
                                           V(0.5f, 0.5f, 0.5f), 100.f, V(1, 1, 1));
        CHECK(c.x == Approx(0.2 * std::cos(to_radians(45)) + 0.5).epsilon(1e-6));
    }
    SECTION("a light behind the surface or exactly at grazing adds nothing") {
        // l = (0, 0.6, -0.8): n.l = -0.8 < 0 -> 0, though h = normalize(l + v) = (0, 0.6, 0.2)/|.| has n.h > 0.
        const V behind = rt::blinn_phong<float>(n, V(0, 0.6f, -0.8f), V(0, 0, -1), V(1, 1, 1), V(1, 1, 1), 1.f,
                                                V(1, 1, 1));
        CHECK((behind.x == 0.f && behind.y == 0.f && behind.z == 0.f));
        // l = +x: n.l = 0 (not > 0) -> 0, even though n.h = cos 45 would give a highlight.
        const V grazing = rt::blinn_phong<float>(n, V(1, 0, 0), V(0, 0, -1), V(1, 1, 1), V(1, 1, 1), 1.f, V(1, 1, 1));
        CHECK((grazing.x == 0.f && grazing.y == 0.f && grazing.z == 0.f));
    }
}

// ---- mirror reflection (FoCG 4.8) -----------------------------------------------------------

TEST_CASE("reflection direction r = d - 2 (d.n) n", "[formula]") {
    // d = (0.6, -0.8, 0), n = +y: d.n = -0.8, r = d + 1.6 n = (0.6, 0.8, 0).
    const V r = rt::reflect<float>(V(0.6f, -0.8f, 0), V(0, 1, 0));
    CHECK(r.x == Approx(0.6f));
    CHECK(r.y == Approx(0.8f));
    CHECK(r.z == 0.f);
    // The normal's side does not matter: n = -y gives the same r.
    const V r2 = rt::reflect<float>(V(0.6f, -0.8f, 0), V(0, -1, 0));
    CHECK(bits(r2.x) == bits(r.x));
    CHECK(bits(r2.y) == bits(r.y));
    // Normal incidence sends the ray straight back: d = -z, n = +z -> r = +z.
    const V back = rt::reflect<float>(V(0, 0, -1), V(0, 0, 1));
    CHECK((back.x == 0.f && back.y == 0.f && back.z == 1.f));
    // General: angle of reflection equals angle of incidence (r.n = -d.n), unit length, and
    // r - d is along n.
    const V n = rt::normalize(V(1, 2, 3));
    const V d = rt::normalize(V(2, -3, -1));
    const V g = rt::reflect(d, n);
    CHECK(rt::dot(g, n) == Approx(-rt::dot(d, n)).epsilon(1e-6));
    CHECK(rt::length(g) == Approx(1.f).epsilon(1e-6));
    const V c = rt::cross(g - d, n);
    CHECK(std::fabs(c.x) + std::fabs(c.y) + std::fabs(c.z) < 1e-6f);
}

// ---- refraction (FoCG 13.1) ----------------------------------------------------------------

namespace {
/// d at incidence angle theta (radians) to the normal n = +y, coming down from above in the xy plane.
V incident(double theta) { return V(float(std::sin(theta)), float(-std::cos(theta)), 0.f); }
}  // namespace

TEST_CASE("refraction obeys Snell's law: eta sin_i = sin_t", "[formula]") {
    // Entering glass (ior 1.5) from vacuum: eta = 1/1.5. At 45 degrees: sin_t = 0.70710678 / 1.5
    // = 0.47140452, cos_t = sqrt(1 - 0.22222222) = 0.88191710: t = (0.47140452, -0.88191710, 0).
    const V n{0, 1, 0};
    V t;
    CHECK(rt::refract<float>(incident(to_radians(45)), n, 1.f / 1.5f, t));
    CHECK(t.x == Approx(0.47140452).epsilon(1e-6));
    CHECK(t.y == Approx(-0.88191710).epsilon(1e-6));
    CHECK(t.z == 0.f);

    // A sweep of angles and etas, on a tilted frame so no component is trivially zero.
    const V nn = rt::normalize(V(1, 2, 3));
    const V tangent = rt::normalize(rt::cross(nn, V(0, 0, 1)));
    for (const float eta : {1.f / 1.5f, 1.f / 1.33f, 1.f / 2.4f, 1.f, 1.2f, 1.5f}) {
        for (int deg = 0; deg < 90; deg += 3) {
            const double theta = to_radians(deg);
            const V d = rt::normalize(tangent * float(std::sin(theta)) - nn * float(std::cos(theta)));
            const double sin_i = std::sin(theta);
            CAPTURE(eta, deg);
            const bool refracts = rt::refract(d, nn, eta, t);
            if (eta * sin_i > 1.0 + 1e-6) {
                CHECK_FALSE(refracts);
                continue;
            }
            if (eta * sin_i > 1.0 - 1e-6) continue;  // too close to critical to call either way
            REQUIRE(refracts);
            const float t_dot_n = rt::dot(t, nn);
            const V tangential = t - nn * t_dot_n;
            CHECK(rt::length(t) == Approx(1.f).epsilon(2e-6));
            CHECK(t_dot_n < 0.f);                                            // crosses to the other side
            CHECK(rt::length(tangential) == Approx(eta * sin_i).margin(2e-6));  // Snell: sin_t = eta sin_i
            CHECK(std::fabs(rt::dot(t, rt::cross(d, nn))) < 2e-6f);             // stays in the plane of incidence
            if (deg > 0) CHECK(rt::dot(tangential, tangent) > 0.f);              // and bends, not flips
        }
    }
}

TEST_CASE("total internal reflection past the critical angle", "[formula]") {
    // Leaving glass: eta = 1.5, critical angle asin(1/1.5) = 41.81 degrees.
    // At 45 degrees: k = 1 - 2.25 (1 - 0.5) = -0.125 < 0: total internal reflection.
    const V n{0, 1, 0};
    V t;
    CHECK_FALSE(rt::refract<float>(incident(to_radians(45)), n, 1.5f, t));
    CHECK_FALSE(rt::refract<float>(incident(to_radians(41.9)), n, 1.5f, t));
    CHECK_FALSE(rt::refract<float>(incident(to_radians(89)), n, 1.5f, t));
    CHECK(rt::refract<float>(incident(to_radians(41.7)), n, 1.5f, t));
    // At 30 degrees it refracts with sin_t = 1.5 * 0.5 = 0.75.
    CHECK(rt::refract<float>(incident(to_radians(30)), n, 1.5f, t));
    CHECK(t.x == Approx(0.75).epsilon(1e-6));
    CHECK(t.y == Approx(-std::sqrt(1.0 - 0.5625)).epsilon(1e-6));
    // Entering (eta < 1) never undergoes TIR, even at grazing.
    CHECK(rt::refract<float>(incident(to_radians(89.9)), n, 1.f / 1.5f, t));
}

TEST_CASE("refraction exactly at the critical angle: k = 0 still refracts, tangent to the surface", "[formula]") {
    // eta = 2, sin_i = 0.5 (critical: eta sin_i = 1). d = (0.5, -0.8660254, 0): in float
    // (d.n)^2 = 0.8660254^2 rounds to exactly 0.75, so k = 1 - 4 (1 - 0.75) = 0 exactly.
    // t = eta (d - n (d.n)) - n sqrt(0) = 2 (0.5, 0, 0) = (1, 0, 0): along the surface.
    const V d{0.5f, -0.8660254f, 0.f};
    REQUIRE(d.y * d.y == 0.75f);
    V t;
    CHECK(rt::refract<float>(d, V(0, 1, 0), 2.f, t));
    CHECK(t.x == 1.f);
    CHECK(t.y == 0.f);
    CHECK(t.z == 0.f);
}

TEST_CASE("refraction entering vs leaving: eta = 1/ior in, ior out, and the path is reversible", "[formula]") {
    // Entering glass at 60 degrees: sin_t = sin 60 / 1.5 = 0.57735027 (= 1/sqrt 3).
    const V n{0, 1, 0};
    const V d = incident(to_radians(60));
    V in;
    REQUIRE(rt::refract<float>(d, n, 1.f / 1.5f, in));
    CHECK(in.x == Approx(std::sin(to_radians(60)) / 1.5).epsilon(1e-6));
    // Leaving along the reversed path (-in, against the inside-facing normal -n, eta = 1.5)
    // must come out along -d: sin_out = 1.5 * 0.57735 = sin 60.
    V out;
    REQUIRE(rt::refract<float>(-in, -n, 1.5f, out));
    CHECK(out.x == Approx(-d.x).epsilon(1e-6));
    CHECK(out.y == Approx(-d.y).epsilon(1e-6));
    CHECK(out.z == Approx(-d.z).margin(1e-7));
    // Normal incidence passes straight through either way.
    V straight;
    REQUIRE(rt::refract<float>(V(0, -1, 0), n, 1.f / 1.5f, straight));
    CHECK((straight.x == 0.f && straight.y == -1.f && straight.z == 0.f));
}

// ---- Schlick (FoCG 13.1) --------------------------------------------------------------------

TEST_CASE("Schlick: R0 at normal incidence, 1 at grazing, monotone in between", "[formula]") {
    // R0 = ((ior - 1)/(ior + 1))^2: 1.5 -> (0.5/2.5)^2 = 0.04; 1.33 -> (0.33/2.33)^2 = 0.0200593;
    // 2.4 -> (1.4/3.4)^2 = 0.1695502; 1 -> 0 (no interface).
    CHECK(rt::schlick<float>(1.f, 1.5f) == Approx(0.04).epsilon(1e-6));
    CHECK(rt::schlick<float>(1.f, 1.33f) == Approx((0.33 / 2.33) * (0.33 / 2.33)).epsilon(1e-5));
    CHECK(rt::schlick<float>(1.f, 2.4f) == Approx((1.4 / 3.4) * (1.4 / 3.4)).epsilon(1e-6));
    CHECK(rt::schlick<float>(1.f, 1.f) == 0.f);
    // Grazing, cos = 0: R = R0 + (1 - R0) * 1 = 1.
    for (const float ior : {1.f, 1.33f, 1.5f, 2.4f}) {
        CAPTURE(ior);
        CHECK(rt::schlick<float>(0.f, ior) == Approx(1.0).epsilon(1e-7));
    }
    // 60 degrees, cos = 0.5, ior 1.5: 0.04 + 0.96 * 0.5^5 = 0.07.
    CHECK(rt::schlick<float>(0.5f, 1.5f) == Approx(0.07).epsilon(1e-6));
    // Non-increasing in cos, within [R0, 1].
    float previous = rt::schlick<float>(0.f, 1.5f);
    for (int i = 1; i <= 1000; ++i) {
        const float r = rt::schlick<float>(float(i) / 1000.f, 1.5f);
        CAPTURE(i, r, previous);
        CHECK(r <= previous);
        CHECK(r >= 0.04f - 1e-8f);
        CHECK(r <= 1.f);
        previous = r;
    }
}

// ---- Beer's law (FoCG 13.1) -----------------------------------------------------------------

TEST_CASE("Beer's law through a known distance", "[formula]") {
    // a = (0.5, 1, 0), t = 2: (e^-1, e^-2, e^0) = (0.36787944, 0.13533528, 1); a = 0 is exactly 1.
    const V b = rt::beer<float>(V(0.5f, 1.f, 0.f), 2.f);
    CHECK(b.x == Approx(std::exp(-1.0)).epsilon(2.4e-7));
    CHECK(b.y == Approx(std::exp(-2.0)).epsilon(2.4e-7));
    CHECK(b.z == 1.f);
    // t = 0 transmits everything.
    const V zero = rt::beer<float>(V(0.5f, 1.f, 3.f), 0.f);
    CHECK((zero.x == 1.f && zero.y == 1.f && zero.z == 1.f));
    // Two legs multiply: T(1.25) T(0.75) = T(2).
    const V l1 = rt::beer<float>(V(0.5f, 1.f, 0.f), 1.25f), l2 = rt::beer<float>(V(0.5f, 1.f, 0.f), 0.75f);
    CHECK(l1.x * l2.x == Approx(b.x).epsilon(1e-6));
    CHECK(l1.y * l2.y == Approx(b.y).epsilon(1e-6));
}

TEST_CASE("Beer's law for an escaped ray (t = inf): 0 where a > 0, 1 where a = 0", "[formula]") {
    const V b = rt::beer<float>(V(0.5f, 1e-20f, 0.f), inf);
    CHECK(bits(b.x) == bits(0.f));
    CHECK(bits(b.y) == bits(0.f));
    CHECK(b.z == 1.f);  // 0 * inf would be NaN: the a = 0 channel must not compute it
}

TEST_CASE("Beer's factor in vacuum (a = 0) is exactly 1 at every distance, so a weight keeps its bits", "[formula]") {
    // shade() (render/path.h) skips Beer's law for packets with no lane in a medium and keeps
    // the weight as it is: that is only the same picture if exp is never reached at a = 0 and
    // w * 1 == w bit for bit. Distances: 0, a denormal, one, a large hit, an escaped ray.
    const float distances[] = {0.f, 1e-40f, 1.f, 3.0e38f, inf};
    const V weights[] = {V(1.f, 1.f, 1.f), V(0.3f, 0.05f, 0.9f), V(1e-30f, 0.f, 6.5e-4f)};
    for (const float t : distances) {
        const V b = rt::beer<float>(V(0.f, 0.f, 0.f), t);
        CHECK(bits(b.x) == bits(1.f));
        CHECK(bits(b.y) == bits(1.f));
        CHECK(bits(b.z) == bits(1.f));
        for (const V& w : weights) {
            const V wb = w * b;
            CHECK(bits(wb.x) == bits(w.x));
            CHECK(bits(wb.y) == bits(w.y));
            CHECK(bits(wb.z) == bits(w.z));
        }
    }
    // Negative zero is not > 0 either: it too gives exactly 1 (the skip tests a > 0, as beer does).
    CHECK(bits(rt::beer<float>(V(-0.f, 0.f, 0.f), 2.f).x) == bits(1.f));
}

// ---- exp and pow (Cephes) ------------------------------------------------------------------

TEST_CASE("rt::exp against std::exp: within 2 ulp over its range", "[formula]") {
    // Every 512th float in [-87.3, 88] (about 4 million points), against the double-precision
    // exp rounded to float. Float bits grow with |x| on both sides of zero.
    std::int64_t worst_ulp = 0;
    double worst_rel = 0;
    float worst_x = 0;
    const auto check = [&](float x) {
        const double ref = std::exp(double(x));
        const float y = rt::exp<float>(x);
        const std::int64_t d = ulp_distance(y, float(ref));
        if (d > worst_ulp) {
            worst_ulp = d;
            worst_x = x;
        }
        worst_rel = std::max(worst_rel, std::fabs(double(y) - ref) / ref);
    };
    for (std::uint32_t u = bits(0.f); rt::test::from_bits(u) <= 88.f; u += 512u) check(rt::test::from_bits(u));
    for (std::uint32_t u = bits(-0.f); rt::test::from_bits(u) >= -87.3f; u += 512u) check(rt::test::from_bits(u));
    check(88.f);
    check(-87.3f);
    CAPTURE(worst_ulp, worst_rel, worst_x);
    CHECK(worst_ulp <= 2);
    CHECK(worst_rel <= 2.4e-7);
}

TEST_CASE("rt::exp special cases", "[formula]") {
    CHECK(bits(rt::exp<float>(0.f)) == bits(1.f));   // e^0 = 1 exactly
    CHECK(bits(rt::exp<float>(-0.f)) == bits(1.f));
    CHECK(bits(rt::exp<float>(-inf)) == bits(0.f));  // e^-inf = 0
    CHECK(rt::exp<float>(inf) == inf);
    CHECK(std::isnan(rt::exp<float>(std::numeric_limits<float>::quiet_NaN())));
    CHECK(rt::exp<float>(-100.f) == 0.f);             // below -87.3: flushed to 0 (documented)
    CHECK(rt::exp<float>(89.f) == inf);               // e^89 > FLT_MAX
    CHECK(rt::exp<float>(1.f) == Approx(2.718281828459045).epsilon(1.2e-7));
    CHECK(rt::exp<float>(-1.f) == Approx(0.36787944117144233).epsilon(1.2e-7));
}

// Regression: rt::exp once clamped its argument to 88.0, so e^x for x in (88.0, 88.7] came back
// as e^88; 2^n is now built in two halves so n = 128 stays representable.
TEST_CASE("rt::exp is accurate up to the float overflow threshold", "[formula]") {
    for (const float x : {88.1f, 88.3f, 88.5f, 88.7f}) {
        CAPTURE(x, rt::exp<float>(x), std::exp(double(x)));
        CHECK(rt::exp<float>(x) == Approx(std::exp(double(x))).epsilon(2.4e-7));
    }
}

TEST_CASE("rt::pow against std::pow", "[formula]") {
    // pow = exp(p log x) in single precision: log x carries a relative error of ~2^-24, which the
    // exponential turns into an absolute error of |p ln x| 2^-24 in the exponent, i.e. a relative
    // error that grows with |p ln x|. So: 2 ulp while |p ln x| <= 1, and 2.4e-7 |p ln x| beyond.
    std::int64_t worst_ulp_small = 0;
    double worst_scaled = 0;
    float wx = 0, wp = 0;
    for (int i = 1; i <= 2000; ++i) {
        const float x = float(i) / 1000.f;  // (0, 2]
        for (const float p : {0.25f, 0.5f, 1.f, 1.5f, 2.f, 3.f, 5.f, 10.f, 16.f, 32.f, 64.f, 100.f, 128.f, 500.f,
                              1000.f}) {
            const double ref = std::pow(double(x), double(p));
            if (ref < 1e-37 || ref > 1e37) continue;
            const float y = rt::pow<float>(x, p);
            const double y_log = std::fabs(double(p) * std::log(double(x)));
            if (y_log <= 1.0) {
                const std::int64_t d = ulp_distance(y, float(ref));
                if (d > worst_ulp_small) { worst_ulp_small = d; wx = x; wp = p; }
            }
            const double scaled = std::fabs(double(y) - ref) / ref / std::max(1.0, y_log);
            worst_scaled = std::max(worst_scaled, scaled);
        }
    }
    CAPTURE(worst_ulp_small, wx, wp, worst_scaled);
    CHECK(worst_ulp_small <= 2);
    CHECK(worst_scaled <= 2.4e-7);
}

TEST_CASE("rt::pow special cases", "[formula]") {
    for (const float p : {0.5f, 1.f, 2.f, 64.f, 1000.f, 1e6f}) {
        CAPTURE(p);
        CHECK(bits(rt::pow<float>(1.f, p)) == bits(1.f));  // log 1 = 0 exactly, e^0 = 1
        CHECK(bits(rt::pow<float>(0.f, p)) == bits(0.f));  // x below 2^-100 gives 0
        CHECK(bits(rt::pow<float>(1e-35f, p)) == bits(0.f));
        CHECK(bits(rt::pow<float>(1e-45f, p)) == bits(0.f));  // a denormal never reaches log
    }
    CHECK(rt::pow<float>(0.5f, 1.f) == 0.5f);
    CHECK(rt::pow<float>(0.5f, 2.f) == 0.25f);
    CHECK(rt::pow<float>(0.75f, 5.f) == Approx(0.2373046875).epsilon(2.4e-7));
    CHECK(rt::pow<float>(4.f, 0.5f) == Approx(2.0).epsilon(2.4e-7));
}

// ---- samplers and the sample hash (FoCG 13.4.1) --------------------------------------------

namespace {
/// The stratum index (0 .. n-1) of an offset u: floor(u n), exact in double for a float u.
int stratum(float u, int n) { return int(std::floor(double(u) * double(n))); }
}  // namespace

TEST_CASE("jittered sampling puts exactly one sample in each of the n x n strata", "[formula]") {
    for (int n = 1; n <= 5; ++n) {
        for (const std::uint32_t seed : {0u, 1u, 0xdeadbeefu}) {
            for (const std::uint32_t pixel : {0u, 1u, 7u, 12345u, 640u * 480u - 1u, 16777215u}) {
                CAPTURE(n, seed, pixel);
                const rt::SamplerSpec spec{1, n, seed};
                std::vector<int> count(std::size_t(n * n), 0);
                for (int s = 0; s < n * n; ++s) {
                    float u = -1, v = -1;
                    rt::sample_offset<float>(spec, pixel, std::uint32_t(s), u, v);
                    CAPTURE(s, u, v);
                    REQUIRE(u >= 0.f);
                    REQUIRE(u < 1.f);
                    REQUIRE(v >= 0.f);
                    REQUIRE(v < 1.f);
                    // Sample s sits in stratum (s mod n, s div n).
                    CHECK(stratum(u, n) == s % n);
                    CHECK(stratum(v, n) == s / n);
                    ++count[std::size_t(stratum(v, n) * n + stratum(u, n))];
                }
                for (int k = 0; k < n * n; ++k) CHECK(count[std::size_t(k)] == 1);
            }
        }
    }
}

// sample_offset computes u = (sx + r0) / n in float. When r0 = k / 2^24 is within an ulp of 1,
// sx + r0 rounds up to sx + 1 (for sx >= 1), and u lands on or past the next stratum's lower
// edge: seed 0, pixel 6673560, sample 1 has r0 = 0.99999994, and gives u = 0.5 exactly with
// n = 4 (stratum 2, should be 1) and u = 0.666666687 > 2/3 with n = 3 (stratum 2, should be 1).
// About one sample in 10^7. Regression: sample_offset now keeps u just below the edge.
TEST_CASE("jittered sampling stays in its stratum when the random offset is 1 - 2^-24", "[formula]") {
    const std::uint32_t pixel = 6673560u, sample = 1u;
    REQUIRE((rt::hash4<std::uint32_t>(0u, pixel, sample, 0u) >> 8) == 0xffffffu);  // r0 = 1 - 2^-24
    for (const int n : {3, 4}) {
        float u = 0, v = 0;
        rt::sample_offset<float>(rt::SamplerSpec{1, n, 0u}, pixel, sample, u, v);
        CAPTURE(n, u);
        CHECK(stratum(u, n) == 1);
    }
}

TEST_CASE("center sampling gives (0.5, 0.5) and random sampling stays in the unit square", "[formula]") {
    float u = -1, v = -1;
    rt::sample_offset<float>(rt::SamplerSpec{0, 1, 123u}, 42u, 3u, u, v);
    CHECK(u == 0.5f);
    CHECK(v == 0.5f);
    double sum_u = 0, sum_v = 0;
    const int count = 20000;
    for (int i = 0; i < count; ++i) {
        rt::sample_offset<float>(rt::SamplerSpec{2, 1, 7u}, std::uint32_t(i / 16), std::uint32_t(i % 16), u, v);
        REQUIRE(u >= 0.f);
        REQUIRE(u < 1.f);
        REQUIRE(v >= 0.f);
        REQUIRE(v < 1.f);
        // random: u, v are exactly the unit floats of dimensions 0 and 1.
        REQUIRE(bits(u) == bits(rt::unit_float<float>(rt::hash4<std::uint32_t>(7u, std::uint32_t(i / 16),
                                                                               std::uint32_t(i % 16), 0u))));
        sum_u += u;
        sum_v += v;
    }
    // Mean of 20000 uniforms: 0.5 +- 0.002 (1 sigma); 0.01 is 5 sigma.
    CHECK(sum_u / count == Approx(0.5).margin(0.01));
    CHECK(sum_v / count == Approx(0.5).margin(0.01));
    // unit_float spans [0, 1) exactly: all-zero bits -> 0, all-one bits -> 1 - 2^-24.
    CHECK(rt::unit_float<float>(0u) == 0.f);
    CHECK(rt::unit_float<float>(0xffffffffu) == 0.99999994f);
    CHECK(rt::unit_float<float>(0xffffffffu) < 1.f);
}

TEST_CASE("the sample hash is a deterministic function of (seed, pixel, sample, dimension)", "[formula]") {
    // Expected values computed once from the implementation (lowbias32 rounds); they pin the
    // sample positions of every render: changing the hash changes every image.
    struct Known { std::uint32_t seed, pixel, sample, dimension, value; };
    const Known known[] = {
        {0, 0, 0, 0, 0xb3350cf5u},     {0, 0, 0, 1, 0xb8947f3fu},  {0, 0, 3, 0, 0xa28156f6u},
        {0, 1, 0, 0, 0xf65a7713u},     {0, 12345, 3, 1, 0x93904867u}, {1, 0, 0, 0, 0xd253236du},
        {1, 1, 3, 1, 0x9b6330ddu},     {42, 0, 0, 0, 0xe03a85d4u}, {42, 12345, 3, 1, 0x3917743au},
    };
    for (const Known& k : known) {
        CAPTURE(k.seed, k.pixel, k.sample, k.dimension);
        CHECK(rt::hash4<std::uint32_t>(k.seed, k.pixel, k.sample, k.dimension) == k.value);
        CHECK(rt::hash4<std::uint32_t>(k.seed, k.pixel, k.sample, k.dimension) ==
              rt::hash4<std::uint32_t>(k.seed, k.pixel, k.sample, k.dimension));
    }
    // Neighbouring counters give different values: 1000 pixels x 4 samples x 2 dimensions x 2 seeds.
    std::set<std::uint32_t> seen;
    int total = 0;
    for (std::uint32_t seed : {0u, 1u})
        for (std::uint32_t pixel = 0; pixel < 1000; ++pixel)
            for (std::uint32_t sample = 0; sample < 4; ++sample)
                for (std::uint32_t dim = 0; dim < 2; ++dim, ++total)
                    seen.insert(rt::hash4<std::uint32_t>(seed, pixel, sample, dim));
    CHECK(int(seen.size()) == total);
    // Changing any one input changes the output.
    const std::uint32_t base = rt::hash4<std::uint32_t>(5u, 100u, 2u, 0u);
    CHECK(rt::hash4<std::uint32_t>(6u, 100u, 2u, 0u) != base);
    CHECK(rt::hash4<std::uint32_t>(5u, 101u, 2u, 0u) != base);
    CHECK(rt::hash4<std::uint32_t>(5u, 100u, 3u, 0u) != base);
    CHECK(rt::hash4<std::uint32_t>(5u, 100u, 2u, 1u) != base);
    // And swapping pixel and sample does too (each input has its own round).
    CHECK(rt::hash4<std::uint32_t>(0u, 2u, 3u, 0u) != rt::hash4<std::uint32_t>(0u, 3u, 2u, 0u));
}

// ---- the pinhole camera (FoCG 4.3) ----------------------------------------------------------

namespace {
rt::CameraFrame frame_of(rt::Float3 eye, rt::Float3 look_at, rt::Float3 up, float fov_y, int w, int h) {
    rt::Scene scene;
    scene.camera.eye = eye;
    scene.camera.look_at = look_at;
    scene.camera.up = up;
    scene.camera.fov_y = fov_y;
    scene.camera.width = w;
    scene.camera.height = h;
    return rt::make_scene_data(scene).camera;
}
/// The angle between two directions, in double and by atan2 (acos of a float dot product
/// near 1 would lose all precision at small angles).
double angle_between(const V& a, const V& b) {
    const double ax = a.x, ay = a.y, az = a.z, bx = b.x, by = b.y, bz = b.z;
    const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
    return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz);
}
}  // namespace

TEST_CASE("camera: the centre ray points along forward, pixel (0,0) is top-left", "[formula]") {
    // eye (0,1,6) looking at the origin: forward = normalize(0,-1,-6); up (0,1,0).
    const rt::CameraFrame cam = frame_of({0, 1, 6}, {0, 0, 0}, {0, 1, 0}, 45.f, 800, 600);
    const V forward(cam.forward), right(cam.right), up(cam.up);
    CHECK(forward.y == Approx(-1.0 / std::sqrt(37.0)).epsilon(1e-6));
    CHECK(forward.z == Approx(-6.0 / std::sqrt(37.0)).epsilon(1e-6));
    CHECK(right.x == Approx(1.0).epsilon(1e-6));  // forward x up points to +x here
    CHECK(up.y > 0.f);
    CHECK(std::fabs(rt::dot(up, forward)) < 1e-6f);

    // The image-plane point (400, 300) is the centre of an 800 x 600 image.
    const rt::Ray<float> centre = rt::camera_ray<float>(cam, 400.f, 300.f);
    CHECK(centre.org.x == 0.f);
    CHECK(centre.org.y == 1.f);
    CHECK(centre.org.z == 6.f);
    CHECK(centre.t_min == 0.f);
    CHECK(angle_between(centre.dir, forward) < 1e-6);
    CHECK(rt::length(centre.dir) == Approx(1.f).epsilon(1e-6));
    // Odd sizes: the centre of pixel (100, 50) of 201 x 101 is the image centre (100.5, 50.5).
    const rt::CameraFrame odd = frame_of({0, 1, 6}, {0, 0, 0}, {0, 1, 0}, 45.f, 201, 101);
    CHECK(angle_between(rt::camera_ray<float>(odd, 100.5f, 50.5f).dir, V(odd.forward)) < 1e-5);

    // Pixel (0,0) at offset (0.5, 0.5): up and to the left of forward.
    const rt::Ray<float> top_left = rt::camera_ray<float>(cam, 0.5f, 0.5f);
    CHECK(rt::dot(top_left.dir, right) < 0.f);
    CHECK(rt::dot(top_left.dir, up) > 0.f);
    // Pixel (799, 599): down and to the right.
    const rt::Ray<float> bottom_right = rt::camera_ray<float>(cam, 799.5f, 599.5f);
    CHECK(rt::dot(bottom_right.dir, right) > 0.f);
    CHECK(rt::dot(bottom_right.dir, up) < 0.f);
}

TEST_CASE("camera: fov_y spans the image height", "[formula]") {
    for (const float fov : {30.f, 45.f, 60.f, 90.f, 120.f}) {
        CAPTURE(fov);
        const rt::CameraFrame cam = frame_of({1, 2, 3}, {-4, 0, 1}, {0, 1, 0}, fov, 640, 480);
        const V forward(cam.forward), up(cam.up);
        const double half = to_radians(fov) / 2;
        // Top edge (i, 0) and bottom edge (i, h) at the middle column: fov_y / 2 from forward.
        const rt::Ray<float> top = rt::camera_ray<float>(cam, 320.f, 0.f);
        const rt::Ray<float> bottom = rt::camera_ray<float>(cam, 320.f, 480.f);
        CHECK(angle_between(top.dir, forward) == Approx(half).epsilon(1e-5));
        CHECK(angle_between(bottom.dir, forward) == Approx(half).epsilon(1e-5));
        CHECK(rt::dot(top.dir, up) > 0.f);
        CHECK(rt::dot(bottom.dir, up) < 0.f);
        // Top and bottom edges are fov_y apart.
        CHECK(angle_between(top.dir, bottom.dir) == Approx(2 * half).epsilon(1e-5));
        // Left edge (0, h/2): atan(tan(fov_y/2) * w/h) from forward (square pixels).
        const rt::Ray<float> left = rt::camera_ray<float>(cam, 0.f, 240.f);
        CHECK(angle_between(left.dir, forward) == Approx(std::atan(std::tan(half) * 640.0 / 480.0)).epsilon(1e-5));
        // A top edge point off the middle column: its elevation above the horizontal plane
        // through forward and right stays at the plane y = half_h (a pinhole projects flat).
        const rt::Ray<float> top_left = rt::camera_ray<float>(cam, 0.f, 0.f);
        const double up_over_forward = double(rt::dot(top_left.dir, up)) / double(rt::dot(top_left.dir, forward));
        CHECK(up_over_forward == Approx(std::tan(half)).epsilon(1e-5));
    }
}
