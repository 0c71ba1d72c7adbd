// Kernel throughput per ISA, data in L1, one thread: ray-sphere and ray-triangle tests/s through
// the probe entry points (ProbeKernels::sphere_hits, ProbeKernels::triangle_hits), and closest-hit rays/s
// against a whole scene (ProbeKernels::closest_hits).
//
// Each sphere/triangle iteration is one call: 1024 rays (SoA, 64-byte aligned, padded to 16)
// against one primitive. About half the rays hit, in random order, so no packet is all-miss
// and the kernels' early exit never fires. SIMD: the probe loop loads the hit record (t, prim) and
// the active flags of every packet and stores the hit record back: that memory traffic is part
// of what these numbers measure (see docs/benchmarks.md). The *_sorted variants put the same
// rays in hit-first order: branches become predictable and all-miss packets take the kernels'
// early exit (a check that neither is what limits the random order).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "bench/bench_common.h"
#include "probes/probes.h"
#include "render/scene_data.h"
#include "scene/load.h"
#include "simd/aligned.h"

namespace {

using rt::simd::Isa;

constexpr int ray_count = 1024;  // 6 x 4 KiB of rays + 8 KiB of hit record + 4 KiB flags: in L1

/// Rays in SoA form, each array 64-byte aligned and padded, with their hit record.
struct RaySet {
    rt::simd::AlignedArray<float> ox{ray_count}, oy{ray_count}, oz{ray_count}, dx{ray_count}, dy{ray_count},
        dz{ray_count}, t{ray_count};
    rt::simd::AlignedArray<std::int32_t> prim{ray_count}, active{ray_count};

    [[nodiscard]] rt::ProbeRays rays() const {
        return {ox.data(), oy.data(), oz.data(), dx.data(), dy.data(), dz.data(), ray_count};
    }
    [[nodiscard]] rt::ProbeHits hits() { return {t.data(), prim.data()}; }
    void reset_hits() {
        for (int i = 0; i < ray_count; ++i) {
            t[std::size_t(i)] = std::numeric_limits<float>::infinity();
            prim[std::size_t(i)] = -1;
        }
    }
    [[nodiscard]] double hit_share() const {
        int n = 0;
        for (int i = 0; i < ray_count; ++i) n += prim[std::size_t(i)] == 0;
        return double(n) / ray_count;
    }
};

/// Rays from origins jittered around (0,0,0) towards points of the square [-s, s]^2 in the
/// plane z = -5, in random order; `s` picks the share that hits the primitive there.
RaySet make_rays(float s, std::uint32_t seed) {
    RaySet r;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> jitter(-0.05f, 0.05f), target(-s, s);
    for (int i = 0; i < ray_count; ++i) {
        const auto k = std::size_t(i);
        r.ox[k] = jitter(rng);
        r.oy[k] = jitter(rng);
        r.oz[k] = jitter(rng);
        const float x = target(rng) - r.ox[k], y = target(rng) - r.oy[k], z = -5.f - r.oz[k];
        const float len = std::sqrt(x * x + y * y + z * z);
        r.dx[k] = x / len;
        r.dy[k] = y / len;
        r.dz[k] = z / len;
        r.active[k] = 1;
    }
    r.reset_hits();
    return r;
}

// Unit sphere at (0,0,-5): its silhouette covers pi/(4 s^2) of the square, 1/2 for s = sqrt(pi/2).
const rt::Float3 sphere_center{0.f, 0.f, -5.f};
constexpr float sphere_radius = 1.f;
const float sphere_square = std::sqrt(3.14159265f / 2.f);
// Triangle (-1,-1) (1,-1) (0,1) in z = -5: half of the square [-1, 1]^2.
const rt::Float3 tri_a{-1.f, -1.f, -5.f}, tri_b{1.f, -1.f, -5.f}, tri_c{0.f, 1.f, -5.f};

/// The same rays reordered hits first (by one scalar pass of `test`), hit record reset.
template <class Test>
void sort_hits_first(RaySet& r, Test&& test) {
    test(rt::probe_kernels(Isa::scalar), r);
    std::vector<int> order(ray_count);
    for (int i = 0; i < ray_count; ++i) order[std::size_t(i)] = i;
    std::stable_partition(order.begin(), order.end(), [&](int i) { return r.prim[std::size_t(i)] == 0; });
    RaySet sorted;
    for (int k = 0; k < ray_count; ++k) {
        const auto i = std::size_t(order[std::size_t(k)]), j = std::size_t(k);
        sorted.ox[j] = r.ox[i]; sorted.oy[j] = r.oy[i]; sorted.oz[j] = r.oz[i];
        sorted.dx[j] = r.dx[i]; sorted.dy[j] = r.dy[i]; sorted.dz[j] = r.dz[i];
        sorted.active[j] = 1;
    }
    sorted.reset_hits();
    r = std::move(sorted);
}

void call_sphere(const rt::ProbeKernels& k, RaySet& r) {
    k.sphere_hits(sphere_center, sphere_radius, r.rays(), r.active.data(), r.hits());
}
void call_triangle(const rt::ProbeKernels& k, RaySet& r) {
    k.triangle_hits(tri_a, tri_b, tri_c, r.rays(), r.active.data(), r.hits());
}

void set_kernel_counters(benchmark::State& state, const rt::ProbeKernels& k, double hit_share) {
    state.SetItemsProcessed(std::int64_t(state.iterations()) * ray_count);
    state.SetLabel(std::string(rt::simd::isa_name(k.isa)) + " x" + std::to_string(k.lanes) + ", tests/s");
    state.counters["lanes"] = k.lanes;
    state.counters["hit_share"] = hit_share;
}

/// One primitive against 1024 rays per iteration; `sorted`: hits first (see the top of the file).
void BM_primitive(benchmark::State& state, Isa isa, bool triangle, bool sorted) {
    if (!rt::bench::isa_available(state, isa)) return;
    const rt::ProbeKernels& k = rt::probe_kernels(isa);
    const auto call = triangle ? &call_triangle : &call_sphere;
    RaySet r = triangle ? make_rays(1.f, 2) : make_rays(sphere_square, 1);
    if (sorted) sort_hits_first(r, call);
    for (auto _ : state) {
        call(k, r);
        benchmark::ClobberMemory();
    }
    set_kernel_counters(state, k, r.hit_share());
}

/// What a list benchmark runs: the list kernel (ProbeKernels::sphere_list_hits /
/// triangle_list_hits) or its ceiling (sphere_list_ceiling / triangle_list_ceiling).
enum class ListRun { kernel, ceiling };

/// 1024 rays against a list of 64 primitives per iteration (ProbeKernels::sphere_list_hits /
/// triangle_list_hits: the brute-force scan of geometry/list_scan.h), or the kernel's ceiling on
/// the same data, run in the same process so that the ratio of the two is a figure the
/// machine's load cancels from. items = ray-primitive tests. For spheres the ceiling is the
/// branch-free form (every packet-sphere takes the square root): the list kernel, which skips
/// it where no lane meets the sphere, runs above it (docs/benchmarks.md, "Primitive kernels,
/// session 9").
// SIMD: the hit record stays in registers across the list.
void BM_primitive_list(benchmark::State& state, Isa isa, bool triangle, ListRun run) {
    if (!rt::bench::isa_available(state, isa)) return;
    const rt::ProbeKernels& k = rt::probe_kernels(isa);
    constexpr int count = 64;
    rt::Spheres spheres;
    rt::Triangles tris;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    for (int i = 0; i < count; ++i) {
        // Small primitives scattered over the target square: each ray hits a few of them.
        const float x = u(rng) * 1.2f, y = u(rng) * 1.2f, z = -5.f - float(i) * 0.01f;
        spheres.add(x, y, z, 0.3f, 0);
        tris.ax.push_back(x - 0.3f); tris.ay.push_back(y - 0.3f); tris.az.push_back(z);
        tris.bx.push_back(x + 0.3f); tris.by.push_back(y - 0.3f); tris.bz.push_back(z);
        tris.cx.push_back(x); tris.cy.push_back(y + 0.3f); tris.cz.push_back(z);
        tris.nx.push_back(0); tris.ny.push_back(0); tris.nz.push_back(1); tris.material.push_back(0);
    }
    RaySet r = make_rays(1.2f, 3);
    for (auto _ : state) {
        r.reset_hits();
        if (run == ListRun::ceiling) {
            if (triangle) k.triangle_list_ceiling(tris, r.rays(), r.t.data());
            else k.sphere_list_ceiling(spheres, r.rays(), r.t.data());
        } else {
            if (triangle) k.triangle_list_hits(tris, r.rays(), r.active.data(), r.hits());
            else k.sphere_list_hits(spheres, r.rays(), r.active.data(), r.hits());
        }
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(std::int64_t(state.iterations()) * ray_count * count);
    state.SetLabel(std::string(rt::simd::isa_name(k.isa)) + " x" + std::to_string(k.lanes) + ", tests/s");
}

/// Closest hit of 1024 coherent camera rays against a whole scene file, through the same query
/// the renderer uses (ProbeKernels::closest_hits: BVH traversal or brute force, whichever the build
/// has): items = closest-hit queries (rays), not ray-primitive tests.
void BM_closest(benchmark::State& state, Isa isa, const char* file) {
    if (!rt::bench::isa_available(state, isa)) return;
    struct Loaded {
        rt::Scene scene;
        std::string error;
    };
    static std::map<std::string, Loaded> cache;
    if (cache.find(file) == cache.end()) {
        Loaded& l = cache[file];
        try {
            l.scene = rt::load_scene_file(file);
        } catch (const std::exception& e) {
            l.error = e.what();
        }
    }
    const Loaded& loaded = cache[file];
    if (!loaded.error.empty()) {
        state.SkipWithError((std::string("cannot load ") + file + ": " + loaded.error).c_str());
        return;
    }
    const rt::Scene& scene = loaded.scene;
    const rt::SceneData data = rt::make_scene_data(scene);
    const rt::ProbeKernels& k = rt::probe_kernels(isa);
    // Rays from the scene's eye through a 32x32 grid of image points: coherent, like primary rays.
    RaySet r;
    const rt::CameraFrame& cam = data.camera;
    for (int i = 0; i < ray_count; ++i) {
        const auto idx = std::size_t(i);
        const float u = (float(i % 32) + 0.5f) / 32.f * 2.f - 1.f, v = 1.f - (float(i / 32) + 0.5f) / 32.f * 2.f;
        float x = cam.forward.x + u * cam.half_w * cam.right.x + v * cam.half_h * cam.up.x;
        float y = cam.forward.y + u * cam.half_w * cam.right.y + v * cam.half_h * cam.up.y;
        float z = cam.forward.z + u * cam.half_w * cam.right.z + v * cam.half_h * cam.up.z;
        const float len = std::sqrt(x * x + y * y + z * z);
        r.ox[idx] = cam.eye.x;
        r.oy[idx] = cam.eye.y;
        r.oz[idx] = cam.eye.z;
        r.dx[idx] = x / len;
        r.dy[idx] = y / len;
        r.dz[idx] = z / len;
        r.active[idx] = 1;
    }
    const rt::ProbeRays rays = r.rays();
    const rt::ProbeHits hits = r.hits();
    for (auto _ : state) {
        r.reset_hits();
        k.closest_hits(data, rays, r.active.data(), hits);
        benchmark::ClobberMemory();
    }
    const auto prims = std::int64_t(scene.spheres.size() + scene.triangles.size());
    int hit = 0;
    for (int i = 0; i < ray_count; ++i) hit += r.prim[std::size_t(i)] >= 0;
    state.SetItemsProcessed(std::int64_t(state.iterations()) * ray_count);
    state.SetLabel(std::string(rt::simd::isa_name(k.isa)) + " x" + std::to_string(k.lanes) + ", " +
                   std::to_string(prims) + " prims, closest-hit rays/s");
    state.counters["lanes"] = k.lanes;
    state.counters["prims"] = double(prims);
    state.counters["hit_share"] = double(hit) / ray_count;
}

void register_kernels() {
    for (Isa isa : rt::bench::all_isas) {
        const std::string name = rt::simd::isa_name(isa);
        benchmark::RegisterBenchmark(("BM_sphere/" + name).c_str(), BM_primitive, isa, false, false);
        benchmark::RegisterBenchmark(("BM_sphere_list64/" + name).c_str(), BM_primitive_list, isa, false,
                                     ListRun::kernel);
        benchmark::RegisterBenchmark(("BM_triangle_list64/" + name).c_str(), BM_primitive_list, isa, true,
                                     ListRun::kernel);
        benchmark::RegisterBenchmark(("BM_triangle/" + name).c_str(), BM_primitive, isa, true, false);
    }
    for (Isa isa : rt::bench::all_isas) {
        const std::string name = rt::simd::isa_name(isa);
        benchmark::RegisterBenchmark(("BM_sphere_sorted/" + name).c_str(), BM_primitive, isa, false, true);
        benchmark::RegisterBenchmark(("BM_triangle_sorted/" + name).c_str(), BM_primitive, isa, true, true);
    }
    for (Isa isa : rt::bench::all_isas) {
        const std::string name = rt::simd::isa_name(isa);
        benchmark::RegisterBenchmark(("BM_sphere_list64_ceiling/" + name).c_str(), BM_primitive_list, isa, false,
                                     ListRun::ceiling);
        benchmark::RegisterBenchmark(("BM_triangle_list64_ceiling/" + name).c_str(), BM_primitive_list, isa, true,
                                     ListRun::ceiling);
    }
    // Not "many_spheres" in the name: the CTest smoke filter matches "sphere".
    const std::pair<const char*, const char*> closest_scenes[] = {
        {"many_balls", "scenes/bench/many_spheres.json"}, {"bunny", "scenes/bench/bunny_mirror.json"}};
    for (const auto& [name, file] : closest_scenes)
        for (Isa isa : rt::bench::all_isas)
            benchmark::RegisterBenchmark(
                ("BM_closest/" + std::string(name) + "/" + rt::simd::isa_name(isa)).c_str(), BM_closest, isa, file)
                ->Unit(benchmark::kMicrosecond);
}

const bool registered = (register_kernels(), true);

}  // namespace
