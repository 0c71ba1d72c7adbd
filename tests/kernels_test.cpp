// Primitive kernels scanned over lists: the one-compare tie rule of a scan in id order (IdOrder::rising,
// core/ray.h) and the list scans (geometry/list_scan.h) against the whole rule in any order, at every width.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "core/ray.h"
#include "geometry/all_kinds.h"
#include "probes/probes.h"
#include "render/intersect.h"
#include "render/scene_data.h"
#include "scene/scene.h"
#include "simd/aligned.h"
#include "test_util.h"

namespace {

using rt::simd::AlignedArray;
using rt::simd::Isa;
using rt::test::Rng;
using V = rt::Vec3<float>;

/// Appends triangle (a, b, c) to `tr` with normal +z and material 0.
void push_triangle(rt::Triangles& tr, V a, V b, V c) {
    tr.ax.push_back(a.x), tr.ay.push_back(a.y), tr.az.push_back(a.z);
    tr.bx.push_back(b.x), tr.by.push_back(b.y), tr.bz.push_back(b.z);
    tr.cx.push_back(c.x), tr.cy.push_back(c.y), tr.cz.push_back(c.z);
    tr.nx.push_back(0), tr.ny.push_back(0), tr.nz.push_back(1), tr.material.push_back(0);
}

constexpr float inf = std::numeric_limits<float>::infinity();

/// Distances where a one-compare rule could go wrong: ties, signed zeros, the smallest
/// subnormal, neighbours in the last place, the largest float, infinity and NaN.
std::vector<float> edge_distances() {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    return {0.f, -0.f, std::numeric_limits<float>::denorm_min(), 1e-30f, 1.f, std::nextafter(1.f, 2.f),
            std::nextafter(1.f, 0.f), 2.5f, std::numeric_limits<float>::max(), inf, nan};
}

TEST_CASE("in rising id order one distance compare gives the mask of the whole tie rule", "[kernels][tie]") {
    const std::vector<float> ts = edge_distances();
    int checked = 0;
    for (const std::int32_t best_id : {rt::no_hit, 0, 5, 1 << 30})
        for (const std::int32_t step : {1, 2, 1000})
            for (const float best_t : ts)
                for (const float t : ts) {
                    if (std::int64_t(best_id) + step > std::numeric_limits<std::int32_t>::max()) continue;
                    const std::int32_t id = best_id + step;  // above the best so far: a scan in id order
                    rt::Hit<float> hit;
                    hit.t = best_t;
                    hit.prim = best_id;
                    CAPTURE(rt::test::describe(t), id, rt::test::describe(best_t), best_id);
                    CHECK(rt::closer<float, rt::IdOrder::rising>(hit, t, id) == rt::beats(t, id, best_t, best_id));
                    CHECK(rt::closer<float, rt::IdOrder::rising>(hit, t, id) == rt::closer(hit, t, id));
                    ++checked;
                }
    CHECK(checked == 4 * 3 * int(ts.size() * ts.size()));
}

TEST_CASE("the one-compare rule needs rising ids: at a tie a lower id met later wins only by the whole rule",
          "[kernels][tie]") {
    rt::Hit<float> hit;
    hit.t = 2.f;
    hit.prim = 7;
    CHECK(rt::closer(hit, 2.f, 3));                          // lower id at the same distance: wins
    CHECK_FALSE(rt::closer<float, rt::IdOrder::rising>(hit, 2.f, 3));  // which t < best_t alone cannot see
    CHECK_FALSE(rt::closer(hit, 2.f, 9));
    CHECK_FALSE(rt::closer<float, rt::IdOrder::rising>(hit, 2.f, 9));
}

/// Rays as the list probes take them, with their in/out hit record and active flags.
struct ListRays {
    std::vector<rt::Ray<float>> rays;
    std::vector<float> t0;          ///< the hit record before the call
    std::vector<std::int32_t> id0;  ///< (a finite t with an id stands for an earlier hit)
    std::vector<std::int32_t> active;
};

/// `n` rays aimed at random primitive points `aim()` from a box around the scene; a share start
/// with an earlier hit or inactive.
template <class Aim>
ListRays make_rays(Rng& rng, int n, Aim&& aim) {
    ListRays r;
    for (int i = 0; i < n; ++i) {
        rt::Ray<float> ray;
        ray.org = rng.in_box(6.f) + V(0.f, 0.f, 10.f);
        ray.dir = rng.chance(0.1) ? rng.unit() : rt::normalize(aim() - ray.org);
        ray.t_min = 0.f;
        r.rays.push_back(ray);
        const bool earlier = rng.chance(0.15);
        r.t0.push_back(earlier ? rng.uniform(5.f, 15.f) : inf);
        r.id0.push_back(earlier ? rng.integer(0, 200) : rt::no_hit);
        r.active.push_back(rng.chance(0.9) ? 1 : 0);
    }
    return r;
}

/// The reference: each active ray against every primitive one at a time, in a shuffled order,
/// by the whole tie rule (IdOrder::any), after the ray's earlier hit.
template <class Test>
std::vector<rt::Hit<float>> reference(const ListRays& r, int count, std::uint32_t seed, Test&& test) {
    std::vector<int> order(static_cast<std::size_t>(count));
    std::iota(order.begin(), order.end(), 0);
    std::mt19937 gen(seed);
    std::vector<rt::Hit<float>> out;
    for (std::size_t i = 0; i < r.rays.size(); ++i) {
        rt::Hit<float> hit;
        hit.t = r.t0[i];
        hit.prim = r.id0[i];
        std::shuffle(order.begin(), order.end(), gen);
        if (r.active[i] != 0)
            for (int k : order) test(std::size_t(k), r.rays[i], hit);
        out.push_back(hit);
    }
    return out;
}

/// Runs a list probe of `isa` on the rays; returns (t, prim) per ray.
template <class Call>
std::vector<rt::Hit<float>> run_probe(const ListRays& r, Call&& call) {
    const int n = int(r.rays.size());
    const std::size_t padded = std::size_t((n + 15) / 16 * 16);
    AlignedArray<float> ox(padded), oy(padded), oz(padded), dx(padded), dy(padded), dz(padded), t(padded);
    AlignedArray<std::int32_t> prim(padded), active(padded);
    for (std::size_t i = 0; i < std::size_t(n); ++i) {
        ox[i] = r.rays[i].org.x, oy[i] = r.rays[i].org.y, oz[i] = r.rays[i].org.z;
        dx[i] = r.rays[i].dir.x, dy[i] = r.rays[i].dir.y, dz[i] = r.rays[i].dir.z;
        t[i] = r.t0[i], prim[i] = r.id0[i], active[i] = r.active[i];
    }
    call(rt::ProbeRays{ox.data(), oy.data(), oz.data(), dx.data(), dy.data(), dz.data(), n}, active.data(),
         rt::ProbeHits{t.data(), prim.data()});
    std::vector<rt::Hit<float>> out(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < std::size_t(n); ++i) out[i].t = t[i], out[i].prim = prim[i];
    return out;
}

void check_same(const char* what, Isa isa, const std::vector<rt::Hit<float>>& want,
                const std::vector<rt::Hit<float>>& got) {
    REQUIRE(got.size() == want.size());
    int differ = 0;
    for (std::size_t i = 0; i < want.size(); ++i) {
        if (rt::test::bits(got[i].t) == rt::test::bits(want[i].t) && got[i].prim == want[i].prim) continue;
        if (++differ <= 5)
            FAIL_CHECK(what << " at " << rt::simd::isa_name(isa) << ", ray " << i << ": got "
                            << rt::test::describe(got[i].t) << " id " << got[i].prim << ", want "
                            << rt::test::describe(want[i].t) << " id " << want[i].prim);
    }
    CHECK(differ == 0);
}

std::vector<Isa> every_isa() {
    std::vector<Isa> isas{Isa::scalar};
    for (Isa isa : rt::test::runnable_simd_isas()) isas.push_back(isa);
    return isas;
}

TEST_CASE("sphere_list_hits gives the whole tie rule's hit in any order, at every width", "[kernels][list]") {
    // 0, 1, 2 and odd counts: the scan's two hit records and its odd last primitive; 3 to 13: the
    // staged scan's pairs in flight (geometry/list_scan.h, closest_in_list_staged: at 16 lanes two
    // pairs ahead, its loop three pairs at a time), each tail after the loop.
    for (const int count : {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 64, 65}) {
        const std::uint32_t seed = 9100u + std::uint32_t(count);
        CAPTURE(count, seed);
        Rng rng(seed);
        rt::Spheres s;
        for (int i = 0; i < count; ++i) {
            // Every third sphere copies an earlier one: exact ties, which the lower id must win.
            const bool copy = i >= 3 && i % 3 == 0;
            const std::size_t j = copy ? std::size_t(rng.integer(0, i - 1)) : 0;
            const V c = copy ? V(s.cx[j], s.cy[j], s.cz[j]) : rng.in_box(3.f);
            const float r = copy ? s.radius[j] : rng.uniform(0.3f, 1.2f);
            s.add(c.x, c.y, c.z, r, 0);
        }
        const ListRays rays = make_rays(rng, 1001, [&] {
            if (count == 0) return rng.in_box(3.f);
            const std::size_t k = std::size_t(rng.integer(0, count - 1));
            return V(s.cx[k], s.cy[k], s.cz[k]) + rng.unit() * (s.radius[k] * rng.uniform(0.f, 1.1f));
        });
        const auto want = reference(rays, count, seed, [&](std::size_t k, const rt::Ray<float>& ray, rt::Hit<float>& h) {
            (void)rt::intersect(rt::sphere_at(s, k), std::int32_t(k), ray, h, true);
        });
        int hits = 0;
        for (const auto& h : want) hits += h.prim >= 0;
        if (count > 0) CHECK(hits > 300);
        for (Isa isa : every_isa())
            check_same("sphere_list_hits", isa, want, run_probe(rays, [&](auto rs, auto act, auto out) {
                           rt::probe_kernels(isa).sphere_list_hits(s, rs, act, out);
                       }));
    }
}

TEST_CASE("triangle_list_hits gives the whole tie rule's hit in any order, at every width", "[kernels][list]") {
    // 33 and 100: the filtered scan's blocks of 32 (geometry/list_scan.h, filter_block).
    for (const int count : {1, 2, 7, 33, 64, 100}) {
        const std::uint32_t seed = 9200u + std::uint32_t(count);
        CAPTURE(count, seed);
        Rng rng(seed);
        rt::Triangles tr;
        const auto add = [&](V a, V b, V c) { push_triangle(tr, a, b, c); };
        const auto vertex = [&](std::size_t k, int v) {
            return v == 0 ? V(tr.ax[k], tr.ay[k], tr.az[k]) : v == 1 ? V(tr.bx[k], tr.by[k], tr.bz[k])
                                                             : V(tr.cx[k], tr.cy[k], tr.cz[k]);
        };
        for (int i = 0; i < count; ++i) {
            if (i >= 3 && i % 3 == 0) {  // a copy of an earlier triangle: exact ties
                const std::size_t j = std::size_t(rng.integer(0, i - 1));
                add(vertex(j, 0), vertex(j, 1), vertex(j, 2));
            } else if (i >= 1 && i % 3 == 1) {  // shares the edge a-b of the one before, the other way round
                const std::size_t j = std::size_t(i - 1);
                add(vertex(j, 1), vertex(j, 0), vertex(j, 0) + rng.in_box(2.f));
            } else {
                const V o = rng.in_box(3.f);
                add(o, o + rng.in_box(2.f), o + rng.in_box(2.f));
            }
        }
        const ListRays rays = make_rays(rng, 1001, [&] {
            const std::size_t k = std::size_t(rng.integer(0, count - 1));
            const float beta = rng.uniform(-0.1f, 1.1f), gamma = rng.chance(0.2) ? 0.f : rng.uniform(-0.1f, 1.1f);
            return vertex(k, 0) + (vertex(k, 1) - vertex(k, 0)) * beta + (vertex(k, 2) - vertex(k, 0)) * gamma;
        });
        const auto want = reference(rays, count, seed, [&](std::size_t k, const rt::Ray<float>& ray, rt::Hit<float>& h) {
            (void)rt::intersect(rt::triangle_at(tr, k), std::int32_t(k), ray, h, true);
        });
        int hits = 0;
        for (const auto& h : want) hits += h.prim >= 0;
        CHECK(hits > 200);
        for (Isa isa : every_isa())
            check_same("triangle_list_hits", isa, want, run_probe(rays, [&](auto rs, auto act, auto out) {
                           rt::probe_kernels(isa).triangle_list_hits(tr, rs, act, out);
                       }));
    }
}

TEST_CASE("triangle_list_hits on packets of one permutation from origins of signed zeros gives the reference at every width",
          "[kernels][list]") {
    // Every ray along -z within 22 degrees (kz = z, swapped: one permutation in every packet, the
    // AxesRay scan, which at 16 lanes forms v + (-o)), from origins whose coordinates are +0 or
    // -0, against triangles with vertices on those coordinates: the bits of the one-at-a-time
    // reference (v - o), signed zeros of the differences included.
    rt::Triangles tr;
    const auto add = [&](V a, V b, V c) { push_triangle(tr, a, b, c); };
    add(V(-0.f, 0.f, -2.f), V(1.f, -0.f, -2.f), V(0.f, 1.f, -2.f));      // a corner on the axis
    add(V(-1.f, -1.f, -3.f), V(1.f, -1.f, -3.f), V(-0.f, 1.f, -3.f));    // around the axis
    add(V(0.f, -0.f, -0.f), V(-1.f, 0.f, -0.f), V(-0.f, -1.f, -0.f));    // in the origins' plane
    add(V(-0.f, 0.f, -2.f), V(0.f, -1.f, -2.f), V(-1.f, -0.f, -2.f));    // the corner's neighbour
    add(V(-1.f, -1.f, -3.f), V(1.f, -1.f, -3.f), V(-0.f, 1.f, -3.f));    // a copy: exact ties
    const int count = int(tr.ax.size());
    Rng rng(9317);
    ListRays rays;
    for (int i = 0; i < 1001; ++i) {
        rt::Ray<float> ray;
        const auto zero = [&] { return rng.chance(0.5) ? 0.f : -0.f; };
        ray.org = V(zero(), zero(), zero());
        ray.dir = rng.chance(0.2) ? V(zero(), zero(), -1.f)
                                  : rt::normalize(V(rng.uniform(-0.4f, 0.4f), rng.uniform(-0.4f, 0.4f), -1.f));
        ray.t_min = 0.f;
        rays.rays.push_back(ray);
        rays.t0.push_back(inf);
        rays.id0.push_back(rt::no_hit);
        rays.active.push_back(1);
    }
    const std::uint32_t seed = 9317u;
    const auto want = reference(rays, count, seed, [&](std::size_t k, const rt::Ray<float>& ray, rt::Hit<float>& h) {
        (void)rt::intersect(rt::triangle_at(tr, k), std::int32_t(k), ray, h, true);
    });
    int hits = 0;
    for (const auto& h : want) hits += h.prim >= 0;
    CHECK(hits > 500);  // the triangle around the axis at z = -3 takes every ray within 18 degrees
    for (Isa isa : every_isa())
        check_same("triangle_list_hits", isa, want, run_probe(rays, [&](auto rs, auto act, auto out) {
                       rt::probe_kernels(isa).triangle_list_hits(tr, rs, act, out);
                   }));
}

TEST_CASE("planes scanned in id order after the tree: coincident planes go to the lower id", "[kernels][list]") {
    rt::Scene scene = rt::test::grey_scene("<kernels_test>", rt::CameraSpec{{0, 1, 8}, {0, 0, 0}, {0, 1, 0}, 45.f, 8, 8});
    const auto add_plane = [&](V p, V n) {
        scene.planes.px.push_back(p.x), scene.planes.py.push_back(p.y), scene.planes.pz.push_back(p.z);
        scene.planes.nx.push_back(n.x), scene.planes.ny.push_back(n.y), scene.planes.nz.push_back(n.z);
        scene.planes.material.push_back(0);
    };
    add_plane(V(0, -1, 0), V(0, 1, 0));
    add_plane(V(0, 2, 0), V(0, -1, 0));
    add_plane(V(0, -1, 0), V(0, 1, 0));  // coincides with plane 0
    add_plane(V(3, 0, 0), V(-1, 0, 0));
    add_plane(V(0, 2, 0), V(0, -1, 0));  // coincides with plane 1
    scene.spheres.add(0.f, -1.f, 0.f, 0.5f, 0);
    const rt::SceneData data = rt::make_scene_data(scene);
    REQUIRE(data.ids.planes() == 5);
    const std::int32_t first_plane = data.ids.count();
    Rng rng(9300u);
    int on_plane = 0;
    for (int i = 0; i < 2000; ++i) {
        rt::Ray<float> ray;
        ray.org = rng.in_box(0.9f);
        ray.dir = rng.unit();
        ray.t_min = 0.f;
        const rt::Hit<float> got = rt::brute_force_closest<float>(data, ray, true);
        // The whole rule over every primitive, planes last-first.
        rt::Hit<float> want;
        for (std::size_t k = scene.planes.size(); k-- > 0;)
            (void)rt::intersect(rt::plane_at(scene.planes, k), first_plane + std::int32_t(k), ray, want, true);
        (void)rt::intersect(rt::sphere_at(scene.spheres, 0), 0, ray, want, true);
        CAPTURE(i, rt::test::describe(got.t), got.prim, rt::test::describe(want.t), want.prim);
        CHECK(rt::test::bits(got.t) == rt::test::bits(want.t));
        CHECK(got.prim == want.prim);
        CHECK(got.prim != first_plane + 2);  // never the copies
        CHECK(got.prim != first_plane + 4);
        on_plane += got.prim >= first_plane;
    }
    CHECK(on_plane > 1000);
}

}  // namespace
