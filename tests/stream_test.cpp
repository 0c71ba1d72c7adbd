// Stream traversal (bvh/stream.h): a whole set of rays through the BVH at once, closest and any hit, equals brute force and the packet and one-ray queries bit for bit at every SIMD width: random and structured ray sets, empty sets, one ray, rays that miss everything, sets larger than the work's capacity and lists that overflow it.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "probes/probes.h"
#include "render/intersect.h"
#include "render/scene_data.h"
#include "scene/append_triangle.h"
#include "probe_rays.h"
#include "test_util.h"

namespace {

using V = rt::Vec3<float>;
using rt::test::Rng;
using Rays = rt::test::ProbeRayColumns;

constexpr float inf = std::numeric_limits<float>::infinity();

rt::Scene empty_scene(const std::string& name) { return rt::test::probe_scene("<stream_test:" + name + ">"); }
using rt::test::add_sphere;
using rt::test::add_triangle;

/// Spheres and triangles scattered in a box of half-width 10 (a tree several levels deep).
rt::Scene cluttered_scene(std::uint32_t seed, int spheres, int triangles, bool plane) {
    rt::Scene scene = empty_scene("cluttered " + std::to_string(seed));
    Rng rng(seed);
    for (int i = 0; i < spheres; ++i) add_sphere(scene, rng.in_box(10.f), rng.uniform(0.05f, 0.6f));
    for (int i = 0; i < triangles; ++i) {
        const V a = rng.in_box(10.f);
        add_triangle(scene, a, a + rng.in_box(0.8f), a + rng.in_box(0.8f));
    }
    if (plane) {  // a floor under everything: the planes' pass after the stream
        scene.planes.px.push_back(0), scene.planes.py.push_back(-11), scene.planes.pz.push_back(0);
        scene.planes.nx.push_back(0), scene.planes.ny.push_back(1), scene.planes.nz.push_back(0);
        scene.planes.material.push_back(0);
    }
    return scene;
}

/// Every SIMD ISA this CPU runs with its probe kernels.
std::vector<const rt::ProbeKernels*> simd_kernels() {
    std::vector<const rt::ProbeKernels*> k;
    for (rt::simd::Isa isa : rt::test::runnable_simd_isas()) k.push_back(&rt::probe_kernels(isa));
    return k;
}

}  // namespace

TEST_CASE("Stream traversal: one ray at a unit sphere hits it at the distance worked out by hand", "[stream]") {
    // From (0, 0, 10) along -z the unit sphere at the origin is met at z = 1: t = 9 exactly (the
    // root 10 - sqrt(100 - 99) is exact in float); its id is 0 (the only primitive).
    rt::Scene scene = empty_scene("one sphere");
    add_sphere(scene, V(0, 0, 0), 1.f);
    const rt::SceneData data = rt::make_scene_data(scene);
    Rays rays(1);
    rays.set(0, V(0, 0, 10), V(0, 0, -1));
    for (const rt::ProbeKernels* k : simd_kernels()) {
        INFO(rt::simd::isa_name(k->isa));
        rt::simd::AlignedArray<float> t(rays.padded), t_max(rays.padded);
        rt::simd::AlignedArray<std::int32_t> prim(rays.padded), occ(rays.padded);
        for (std::size_t i = 0; i < rays.padded; ++i) t[i] = inf, prim[i] = rt::no_hit;
        k->stream_closest_hits(data, rays.probe(), rt::ProbeHits{t.data(), prim.data()}, 0, 0);
        CHECK(prim[0] == 0);
        CHECK(t[0] == 9.f);
        // Blocked within (0, 9.5), not within (0, 9): the segment is open at its end.
        t_max[0] = 9.5f;
        k->stream_any_hits(data, rays.probe(), t_max.data(), occ.data(), 0, 0);
        CHECK(occ[0] == 1);
        t_max[0] = 9.f;
        k->stream_any_hits(data, rays.probe(), t_max.data(), occ.data(), 0, 0);
        CHECK(occ[0] == 0);
    }
}

TEST_CASE("Stream traversal: an empty set of rays writes nothing", "[stream]") {
    const rt::Scene scene = cluttered_scene(7301, 50, 50, false);  // the scene data points into it
    const rt::SceneData data = rt::make_scene_data(scene);
    Rays rays(0);
    for (const rt::ProbeKernels* k : simd_kernels()) {
        rt::simd::AlignedArray<float> t(16), t_max(16);
        rt::simd::AlignedArray<std::int32_t> prim(16), occ(16);
        for (int i = 0; i < 16; ++i) t[i] = 5.f, prim[i] = 123, occ[i] = -7;
        k->stream_closest_hits(data, rays.probe(), rt::ProbeHits{t.data(), prim.data()}, 0, 0);
        k->stream_any_hits(data, rays.probe(), t_max.data(), occ.data(), 0, 0);
        for (int i = 0; i < 16; ++i) {
            CHECK(t[i] == 5.f);
            CHECK(prim[i] == 123);
            CHECK(occ[i] == -7);
        }
    }
}

TEST_CASE("Stream traversal: rays that miss everything keep no hit and are not blocked", "[stream]") {
    // Every primitive lies in the box of half-width 10.6; rays start outside it and point away.
    const rt::Scene scene = cluttered_scene(7302, 200, 200, false);  // the scene data points into it
    const rt::SceneData data = rt::make_scene_data(scene);
    Rng rng(7303);
    Rays rays(300);
    for (std::size_t i = 0; i < rays.count; ++i) {
        const V d = rng.unit();
        rays.set(i, d * 20.f, d);
    }
    for (const rt::ProbeKernels* k : simd_kernels()) {
        INFO(rt::simd::isa_name(k->isa));
        rt::simd::AlignedArray<float> t(rays.padded), t_max(rays.padded);
        rt::simd::AlignedArray<std::int32_t> prim(rays.padded), occ(rays.padded);
        for (std::size_t i = 0; i < rays.padded; ++i) t[i] = inf, prim[i] = rt::no_hit, t_max[i] = inf;
        k->stream_closest_hits(data, rays.probe(), rt::ProbeHits{t.data(), prim.data()}, 0, 0);
        k->stream_any_hits(data, rays.probe(), t_max.data(), occ.data(), 0, 0);
        int hit = 0, blocked = 0;
        for (std::size_t i = 0; i < rays.count; ++i) {
            hit += prim[i] != rt::no_hit || t[i] != inf ? 1 : 0;
            blocked += occ[i] != 0 ? 1 : 0;
        }
        CHECK(hit == 0);
        CHECK(blocked == 0);
    }
}

TEST_CASE("Stream traversal: a scene without primitives leaves every ray a miss", "[stream]") {
    const rt::Scene scene = empty_scene("nothing");  // the scene data points into it
    const rt::SceneData data = rt::make_scene_data(scene);
    Rays rays(20);
    for (std::size_t i = 0; i < rays.count; ++i) rays.set(i, V(0, 0, 10), V(0, 0, -1));
    for (const rt::ProbeKernels* k : simd_kernels()) {
        rt::simd::AlignedArray<float> t(rays.padded), t_max(rays.padded);
        rt::simd::AlignedArray<std::int32_t> prim(rays.padded), occ(rays.padded);
        for (std::size_t i = 0; i < rays.padded; ++i) t[i] = inf, prim[i] = rt::no_hit, t_max[i] = inf, occ[i] = -1;
        k->stream_closest_hits(data, rays.probe(), rt::ProbeHits{t.data(), prim.data()}, 0, 0);
        k->stream_any_hits(data, rays.probe(), t_max.data(), occ.data(), 0, 0);
        for (std::size_t i = 0; i < rays.count; ++i) {
            CHECK(prim[i] == rt::no_hit);
            CHECK(occ[i] == 0);
        }
    }
}

TEST_CASE("Stream traversal: random rays, one ray, sets of every small size and a set larger than the work equal brute force",
          "[stream]") {
    const rt::Scene scene = cluttered_scene(7304, 400, 600, true);  // the scene data points into it
    const rt::SceneData data = rt::make_scene_data(scene);
    Rng rng(7305);
    // Sizes around the lane counts and the list thresholds, one ray, and 3000 rays: three
    // pieces of the per-thread work (1024 rays).
    for (const std::size_t n : {std::size_t(1), std::size_t(2), std::size_t(3), std::size_t(5), std::size_t(8),
                                std::size_t(15), std::size_t(17), std::size_t(33), std::size_t(3000)}) {
        Rays rays(n);
        for (std::size_t i = 0; i < n; ++i) {
            const V o = rng.in_box(14.f);
            rays.set(i, o, rng.chance(0.5) ? rng.unit() : rt::normalize(rng.in_box(8.f) - o));
        }
        (void)rt::test::check_against_brute_force(data, rays, rng, std::to_string(n) + " random rays");
    }
}

TEST_CASE("Stream traversal: structured sets (a camera grid, its reflections off a sphere, shadow rays to a light) equal brute force",
          "[stream]") {
    rt::Scene scene = cluttered_scene(7306, 300, 800, true);
    add_sphere(scene, V(0, 0, 0), 3.f);  // a big mirror ball in the middle
    const rt::SceneData data = rt::make_scene_data(scene);
    Rng rng(7307);
    // A 32 x 32 grid of camera rays from (0, 0, 30) at the ball: coherent, one octant per quadrant.
    Rays camera(1024);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            const V target(float(x - 16) * 0.25f, float(y - 16) * 0.25f, 0.f);
            camera.set(std::size_t(y * 32 + x), V(0, 0, 30), rt::normalize(target - V(0, 0, 30)));
        }
    (void)rt::test::check_against_brute_force(data, camera, rng, "camera grid");
    // Their reflections off the ball (where they meet it): incoherent secondary rays, each
    // starting on the sphere (nudged outward) as the renderer's do.
    Rays reflected(1024);
    std::size_t m = 0;
    for (std::size_t i = 0; i < camera.count; ++i) {
        const rt::Ray<float> r = camera.ray(i);
        const V oc = r.org;  // the ball is at the origin
        const float b = rt::dot(oc, r.dir), c = rt::dot(oc, oc) - 9.f, disc = b * b - c;
        if (disc < 0.f) continue;
        const V p = r.org + r.dir * (-b - std::sqrt(disc));
        const V nrm = rt::normalize(p);
        const V d = r.dir - nrm * (2.f * rt::dot(r.dir, nrm));
        reflected.set(m++, p + nrm * 1e-3f, rt::normalize(d));
    }
    REQUIRE(m > 100);
    reflected.count = m;
    (void)rt::test::check_against_brute_force(data, reflected, rng, "reflections off the ball");
    // Shadow rays from random points towards one light.
    Rays shadow(700);
    const V light(5, 25, 5);
    for (std::size_t i = 0; i < shadow.count; ++i) {
        const V p = rng.in_box(10.f);
        shadow.set(i, p, rt::normalize(light - p));
    }
    (void)rt::test::check_against_brute_force(data, shadow, rng, "shadow rays");
}

TEST_CASE("Stream traversal: lists that overflow a tiny work fall back to the one-ray walk and still equal brute force",
          "[stream]") {
    // A work of 3 rays per piece and 3 list ids overflows at the first node whose children's
    // lists hold more than 3 ids; a work of 64 rays and 100 ids somewhere below.
    const rt::Scene scene = cluttered_scene(7308, 500, 500, false);  // the scene data points into it
    const rt::SceneData data = rt::make_scene_data(scene);
    Rng rng(7309);
    Rays rays(400);
    for (std::size_t i = 0; i < rays.count; ++i) {
        const V o = rng.in_box(12.f);
        rays.set(i, o, rt::normalize(rng.in_box(6.f) - o));
    }
    std::vector<rt::Hit<float>> want(rays.count);
    for (std::size_t i = 0; i < rays.count; ++i) want[i] = rt::brute_force_closest<float>(data, rays.ray(i), true);
    for (const rt::ProbeKernels* k : simd_kernels()) {
        for (const auto& [piece, arena] : {std::pair{3, 3}, std::pair{64, 100}, std::pair{1, 1}}) {
            INFO(rt::simd::isa_name(k->isa) << " work " << piece << " rays, " << arena << " ids");
            rt::simd::AlignedArray<float> t(rays.padded), t_max(rays.padded);
            rt::simd::AlignedArray<std::int32_t> prim(rays.padded), occ(rays.padded);
            for (std::size_t i = 0; i < rays.padded; ++i) t[i] = inf, prim[i] = rt::no_hit;
            for (std::size_t i = 0; i < rays.count; ++i) t_max[i] = want[i].prim == rt::no_hit ? inf : std::nextafter(want[i].t, inf);
            k->stream_closest_hits(data, rays.probe(), rt::ProbeHits{t.data(), prim.data()}, piece, arena);
            k->stream_any_hits(data, rays.probe(), t_max.data(), occ.data(), piece, arena);
            int wrong = 0;
            for (std::size_t i = 0; i < rays.count; ++i) {
                const bool same = prim[i] == want[i].prim && rt::test::bits(t[i]) == rt::test::bits(want[i].t) &&
                                  occ[i] == (want[i].prim != rt::no_hit ? 1 : 0);
                wrong += same ? 0 : 1;
            }
            CHECK(wrong == 0);
        }
    }
}
