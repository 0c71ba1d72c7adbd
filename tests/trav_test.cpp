// BVH traversal: queries whose rays reach the leaves of only some kinds (each kind's ray is prepared on first use), and nodes with 1 to 8 children (narrow widths stop at the unused slots), equal brute force bit for bit at every width.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "probes/probes.h"
#include "render/intersect.h"
#include "render/scene_data.h"
#include "scene/append_triangle.h"
#include "simd/aligned.h"
#include "test_util.h"

namespace {

using rt::simd::AlignedArray;
using V = rt::Vec3<float>;
using rt::test::Rng;

constexpr float inf = std::numeric_limits<float>::infinity();

rt::Scene empty_scene(const std::string& name) {
    return rt::test::grey_scene("<trav_test:" + name + ">", rt::CameraSpec{{0, 0, 10}, {0, 0, 0}, {0, 1, 0}, 45.f, 16, 16});
}

void add_sphere(rt::Scene& s, const V& c, float r) {
    s.spheres.cx.push_back(c.x);
    s.spheres.cy.push_back(c.y);
    s.spheres.cz.push_back(c.z);
    s.spheres.radius.push_back(r);
    s.spheres.material.push_back(0);
}

void add_triangle(rt::Scene& s, const V& a, const V& b, const V& c) {
    (void)rt::append_triangle(s.triangles, rt::Float3{a.x, a.y, a.z}, rt::Float3{b.x, b.y, b.z},
                              rt::Float3{c.x, c.y, c.z}, 0);
}

/// Rays as SoA columns padded to 16 lanes, for the probe kernels.
struct Rays {
    explicit Rays(std::size_t n)
        : count(n), padded((n + 15) / 16 * 16), ox(padded), oy(padded), oz(padded), dx(padded), dy(padded),
          dz(padded) {}
    void set(std::size_t i, const V& o, const V& d) {
        ox[i] = o.x, oy[i] = o.y, oz[i] = o.z, dx[i] = d.x, dy[i] = d.y, dz[i] = d.z;
    }
    [[nodiscard]] rt::Ray<float> ray(std::size_t i) const {
        rt::Ray<float> r;
        r.org = V(ox[i], oy[i], oz[i]);
        r.dir = V(dx[i], dy[i], dz[i]);
        return r;
    }
    [[nodiscard]] rt::ProbeRays probe() const {
        return {ox.data(), oy.data(), oz.data(), dx.data(), dy.data(), dz.data(), int(count)};
    }
    std::size_t count, padded;
    AlignedArray<float> ox, oy, oz, dx, dy, dz;
};

/// Closest and any hit of every ray through the BVH, at width 1 and at every SIMD width this CPU
/// runs, against brute force: the same primitive and the same t bits; occluded within
/// (0, t_max) exactly when brute force hits nearer than t_max. Returns how many rays hit.
std::size_t check_against_brute_force(const rt::Scene& scene, const Rays& rays, Rng& rng) {
    const rt::SceneData data = rt::make_scene_data(scene);
    const std::size_t n = rays.count;
    std::vector<rt::Hit<float>> want(n);
    AlignedArray<float> t_max(rays.padded);
    std::vector<std::int32_t> want_blocked(n);
    std::size_t hits = 0;
    for (std::size_t i = 0; i < n; ++i) {
        want[i] = rt::brute_force_closest<float>(data, rays.ray(i), true);
        hits += want[i].prim != rt::no_hit ? 1 : 0;
        // Half the segments end just past the hit (blocked), half at it (not blocked: open end).
        t_max[i] = want[i].prim == rt::no_hit ? inf : rng.chance(0.5) ? std::nextafter(want[i].t, inf) : want[i].t;
        want_blocked[i] = want[i].prim != rt::no_hit && want[i].t < t_max[i] ? 1 : 0;
    }
    std::size_t wrong = 0;
    std::ostringstream first;
    const auto expect = [&](const std::string& what, std::size_t i, std::int32_t prim, float t, std::int32_t blocked) {
        if (prim == want[i].prim && rt::test::bits(t) == rt::test::bits(want[i].t) && blocked == want_blocked[i])
            return;
        if (wrong++ < 4)
            first << what << " ray " << i << ": prim " << prim << " t " << rt::test::describe(t) << " blocked "
                  << blocked << ", brute force prim " << want[i].prim << " t " << rt::test::describe(want[i].t)
                  << " blocked " << want_blocked[i] << "\n";
    };
    for (std::size_t i = 0; i < n; ++i) {
        const rt::Hit<float> got = rt::intersect_closest<float>(data, rays.ray(i), true);
        const bool blocked = rt::occluded<float>(data, rays.ray(i), t_max[i], true);
        expect("width 1", i, got.prim, got.t, blocked ? 1 : 0);
    }
    AlignedArray<std::int32_t> active(rays.padded);
    for (std::size_t i = 0; i < rays.padded; ++i) active[i] = i < n ? 1 : 0;
    for (rt::simd::Isa isa : rt::test::runnable_simd_isas()) {
        const rt::ProbeKernels& k = rt::probe_kernels(isa);
        AlignedArray<float> t(rays.padded);
        AlignedArray<std::int32_t> prim(rays.padded), occ(rays.padded);
        for (std::size_t i = 0; i < rays.padded; ++i) t[i] = inf, prim[i] = rt::no_hit, occ[i] = -1;
        k.closest_hits(data, rays.probe(), active.data(), rt::ProbeHits{t.data(), prim.data()});
        k.any_hits(data, rays.probe(), t_max.data(), active.data(), occ.data());
        for (std::size_t i = 0; i < n; ++i) expect(rt::simd::isa_name(isa), i, prim[i], t[i], occ[i]);
    }
    INFO(scene.path << ": " << n << " rays, " << hits << " hit; first mismatches:\n" << first.str());
    CHECK(wrong == 0);
    return hits;
}

}  // namespace

TEST_CASE("Traversal: rays that reach the leaves of one kind, the other or both equal brute force", "[trav]") {
    // Spheres around x = -20, triangles around x = +20: a ray from the left cluster towards
    // the right one may reach sphere leaves only, triangle leaves only, or sphere leaves first
    // and triangle leaves later in the same query (its triangle ray prepared then).
    rt::Scene scene = empty_scene("spheres left, triangles right");
    Rng rng(9101);
    for (int i = 0; i < 300; ++i) add_sphere(scene, V(-20, 0, 0) + rng.in_box(6.f), rng.uniform(0.1f, 0.8f));
    for (int i = 0; i < 300; ++i) {
        const V a = V(20, 0, 0) + rng.in_box(6.f);
        add_triangle(scene, a, a + rng.in_box(1.f), a + rng.in_box(1.f));
    }
    Rays rays(6000);
    for (std::size_t i = 0; i < rays.count; ++i) {
        const int from = int(i % 3);  // left cluster, right cluster, or between them
        const V o = from == 0 ? V(-20, 0, 0) + rng.in_box(8.f) : from == 1 ? V(20, 0, 0) + rng.in_box(8.f)
                                                                        : V(0, 0, 0) + rng.in_box(4.f);
        // Aimed at one of the clusters, or anywhere.
        const int to = rng.integer(0, 2);
        const V target = to == 0 ? V(-20, 0, 0) + rng.in_box(6.f) : to == 1 ? V(20, 0, 0) + rng.in_box(6.f)
                                                                         : o + rng.unit();
        rays.set(i, o, rt::normalize(target - o));
    }
    const std::size_t hits = check_against_brute_force(scene, rays, rng);
    CHECK(hits > rays.count / 4);  // the rays do reach the primitives
}

TEST_CASE("Traversal: nodes with 1 to 8 children equal brute force at every width", "[trav]") {
    // n spheres on a line collapse into a root of n children up to 8, and beyond 8 into nodes
    // whose child slots are partly unused; narrow widths stop the node test at those slots.
    for (int n = 1; n <= 20; ++n) {
        rt::Scene scene = empty_scene(std::to_string(n) + " spheres on a line, a triangle over each");
        Rng rng(9200 + std::uint32_t(n));
        for (int i = 0; i < n; ++i) {
            const float x = float(i) * 3.f;
            add_sphere(scene, V(x, 0, 0), 1.f);
            // Every other sphere has a triangle above it, in a leaf of its own or shared.
            if (i % 2 == 0) add_triangle(scene, V(x - 1, 2, -1), V(x + 1, 2, -1), V(x, 2, 1));
        }
        Rays rays(800);
        for (std::size_t i = 0; i < rays.count; ++i) {
            const V o(rng.uniform(-5.f, 3.f * float(n) + 5.f), rng.uniform(-6.f, 6.f), rng.uniform(-6.f, 6.f));
            const V target(rng.uniform(-1.f, 3.f * float(n)), rng.uniform(-1.f, 2.5f), rng.uniform(-1.f, 1.f));
            rays.set(i, o, rt::normalize(target - o));
        }
        const std::size_t hits = check_against_brute_force(scene, rays, rng);
        CHECK(hits > 0);
    }
}
