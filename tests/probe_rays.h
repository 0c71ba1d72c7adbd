// Rays as SoA columns padded to 16 lanes, the input of the probe kernels (tests/probes/probes.h), and the check of the BVH queries on them against brute force.
#pragma once

#include <catch2/catch.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/ray.h"
#include "probes/probes.h"
#include "render/intersect.h"
#include "render/scene_data.h"
#include "scene/append_triangle.h"
#include "simd/aligned.h"
#include "test_util.h"

namespace rt::test {

/// An empty test scene of one grey material, camera at (0, 0, 10) looking at the origin, 16x16.
inline Scene probe_scene(const std::string& name) {
    return grey_scene(name, CameraSpec{{0, 0, 10}, {0, 0, 0}, {0, 1, 0}, 45.f, 16, 16});
}

/// Appends a sphere (material 0) to a test scene.
inline void add_sphere(Scene& s, const Vec3<float>& c, float r) {
    s.spheres.add(c.x, c.y, c.z, r, 0);
}

/// Appends a triangle (material 0) to a test scene.
inline void add_triangle(Scene& s, const Vec3<float>& a, const Vec3<float>& b, const Vec3<float>& c) {
    (void)append_triangle(s.triangles, Float3{a.x, a.y, a.z}, Float3{b.x, b.y, b.z}, Float3{c.x, c.y, c.z}, 0);
}

/// `count` rays, each column padded to a multiple of 16 floats so every ISA's packets stay inside.
struct ProbeRayColumns {
    using V = Vec3<float>;
    explicit ProbeRayColumns(std::size_t n)
        : count(n), padded((n + 15) / 16 * 16), ox(padded), oy(padded), oz(padded), dx(padded), dy(padded),
          dz(padded) {}
    void set(std::size_t i, const V& o, const V& d) {
        ox[i] = o.x, oy[i] = o.y, oz[i] = o.z, dx[i] = d.x, dy[i] = d.y, dz[i] = d.z;
    }
    [[nodiscard]] Ray<float> ray(std::size_t i) const {
        Ray<float> r;
        r.org = V(ox[i], oy[i], oz[i]);
        r.dir = V(dx[i], dy[i], dz[i]);
        return r;
    }
    [[nodiscard]] ProbeRays probe() const {
        return {ox.data(), oy.data(), oz.data(), dx.data(), dy.data(), dz.data(), int(count)};
    }
    std::size_t count, padded;
    simd::AlignedArray<float> ox, oy, oz, dx, dy, dz;
};

/// Closest and any hit of every ray through the BVH, at width 1 and at every SIMD width this CPU
/// runs (packets, and the stream traversal of all rays at once), against brute force: the same primitive and the same t bits; occluded within
/// (0, t_max) exactly when brute force hits nearer than t_max. Returns how many rays hit.
/// The SIMD widths trace the rays i with i % every == 0 only (every > 1: packets of few live
/// lanes), and must leave the others' hits untouched.
inline std::size_t check_against_brute_force(const SceneData& data, const ProbeRayColumns& rays, Rng& rng,
                                             const std::string& what, std::size_t every = 1) {
    constexpr float inf = std::numeric_limits<float>::infinity();
    const std::size_t n = rays.count;
    std::vector<Hit<float>> want(n);
    simd::AlignedArray<float> t_max(rays.padded);
    std::vector<std::int32_t> want_blocked(n);
    std::size_t hits = 0;
    for (std::size_t i = 0; i < n; ++i) {
        want[i] = brute_force_closest<float>(data, rays.ray(i), true);
        hits += want[i].prim != no_hit ? 1 : 0;
        // Half the segments end just past the hit (blocked), half at it (not blocked: open end).
        t_max[i] = want[i].prim == no_hit ? inf : rng.chance(0.5) ? std::nextafter(want[i].t, inf) : want[i].t;
        want_blocked[i] = want[i].prim != no_hit && want[i].t < t_max[i] ? 1 : 0;
    }
    std::size_t wrong = 0;
    std::ostringstream first;
    const auto expect = [&](const std::string& width, std::size_t i, std::int32_t prim, float t, std::int32_t blocked) {
        if (prim == want[i].prim && test::bits(t) == test::bits(want[i].t) && blocked == want_blocked[i])
            return;
        if (wrong++ < 4)
            first << width << " ray " << i << ": prim " << prim << " t " << test::describe(t) << " blocked "
                  << blocked << ", brute force prim " << want[i].prim << " t " << test::describe(want[i].t)
                  << " blocked " << want_blocked[i] << "\n";
    };
    for (std::size_t i = 0; i < n; ++i) {
        const Hit<float> got = intersect_closest<float>(data, rays.ray(i), true);
        const bool blocked = occluded<float>(data, rays.ray(i), t_max[i], true);
        expect("width 1", i, got.prim, got.t, blocked ? 1 : 0);
    }
    simd::AlignedArray<std::int32_t> active(rays.padded);
    for (std::size_t i = 0; i < rays.padded; ++i) active[i] = i < n && i % every == 0 ? 1 : 0;
    for (simd::Isa isa : test::runnable_simd_isas()) {
        const ProbeKernels& k = probe_kernels(isa);
        simd::AlignedArray<float> t(rays.padded);
        simd::AlignedArray<std::int32_t> prim(rays.padded), occ(rays.padded);
        for (std::size_t i = 0; i < rays.padded; ++i) t[i] = inf, prim[i] = no_hit, occ[i] = -1;
        k.closest_hits(data, rays.probe(), active.data(), ProbeHits{t.data(), prim.data()});
        k.any_hits(data, rays.probe(), t_max.data(), active.data(), occ.data());
        for (std::size_t i = 0; i < n; ++i) {
            if (active[i] != 0) expect(simd::isa_name(isa), i, prim[i], t[i], occ[i]);
            else if ((prim[i] != no_hit || t[i] != inf) && wrong++ < 4)
                first << simd::isa_name(isa) << " ray " << i << " is not active, but its hit was written\n";
        }
        // The stream traversal (bvh/stream.h) of all rays at once: with the per-thread work, and
        // with a work of 7 rays and 40 list ids (pieces of 7 rays, lists that overflow into the
        // one-ray walk).
        for (const auto& [piece, arena] : {std::pair{0, 0}, std::pair{7, 40}}) {
            const std::string name = std::string(simd::isa_name(isa)) + (piece == 0 ? " stream" : " stream 7/40");
            for (std::size_t i = 0; i < rays.padded; ++i) t[i] = inf, prim[i] = no_hit, occ[i] = -1;
            k.stream_closest_hits(data, rays.probe(), ProbeHits{t.data(), prim.data()}, piece, arena);
            k.stream_any_hits(data, rays.probe(), t_max.data(), occ.data(), piece, arena);
            for (std::size_t i = 0; i < n; ++i) expect(name, i, prim[i], t[i], occ[i]);
        }
    }
    INFO(what << ": " << n << " rays, " << hits << " hit; first mismatches:\n" << first.str());
    CHECK(wrong == 0);
    return hits;
}

}  // namespace rt::test
