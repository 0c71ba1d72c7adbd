// The staged sphere list scan (geometry/list_scan.h) against variants of its first step that move
// sums from the FP add pipes to the FMA pipes as fma(a, 1, b) (the same bits as a + b), on the
// data of BM_sphere_list64 (64 spheres of radius 0.3, 1024 rays), interleaved, medians of 61
// rounds (docs/benchmarks.md, "Primitive kernels, session 10"). AVX-512 only (the fma is an
// intrinsic here). Built with the kernels' flags when CMake is configured with -DRAYLANES_EXPERIMENTS=ON:
//
//   cmake --preset release -DRAYLANES_EXPERIMENTS=ON
//   cmake --build --preset release --target rt_experiment_sphere_list_variants_avx512
//   build/release/experiments/sphere_list_variants_avx512 3.1   # the core clock in GHz, for cycles per packet
//
// Every variant is checked against the committed scan, bit for bit, before it is timed.
#include <immintrin.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include "geometry/list_scan.h"
#include "geometry/sphere.h"
#include "simd/aligned.h"

using namespace rt;
using F = simd::Batch<ARCH>;
using M = simd::Mask<F>;
using I = simd::Int<F>;
constexpr int N = 1024, W = simd::lanes<F>;

/// a + b as fma(a, 1, b): one rounding of the exact a + b, the same bits, on an FMA pipe.
F fma_add(const F& a, const F& b) { return F(_mm512_fmadd_ps(a, F(1.f), b)); }
/// a - b as -(b * 1) + a.
F fma_sub(const F& a, const F& b) { return F(_mm512_fnmadd_ps(b, F(1.f), a)); }

/// Variant V of the sphere kind: 1 h's two sums on the FMA pipes, 2 |off|^2's, 3 both, 4 the
/// three subtractions of off.
template <int V>
struct VariantKind {
    using Arrays = Spheres;
    static std::size_t size(const Spheres& s) { return s.size(); }
};

namespace rt {
RT_ISA_BEGIN
template <int V>
struct KindTests<VariantKind<V>> {
    using Base = KindTests<SphereKind>;
    static constexpr bool staged = true;
    template <class Float>
    using StagedRay = Base::StagedRay<Float>;
    static bool staged_ready(const Spheres& s) { return Base::staged_ready(s); }
    static StagedSphere staged_at(const Spheres& s, std::size_t i) { return Base::staged_at(s, i); }
    static StagedRay<F> staged_ray(const Ray<F>& ray) { return Base::staged_ray(ray); }
    RT_INLINE static M meet(const StagedSphere& s, const StagedRay<F>& r, const M& active, F& h, F& miss) {
        const Vec3<F> oc{F(s.cx) + r.neg_org.x, F(s.cy) + r.neg_org.y, F(s.cz) + r.neg_org.z};
        const Vec3<F>& d = r.ray.dir;
        if constexpr (V == 1 || V == 3) h = fma_add(fma_add(d.x * oc.x, d.y * oc.y), d.z * oc.z);
        else h = dot(d, oc);
        const Vec3<F> off = V == 4 ? Vec3<F>{fma_sub(oc.x, d.x * h), fma_sub(oc.y, d.y * h), fma_sub(oc.z, d.z * h)}
                                   : oc - d * h;
        const F len2 = V == 2 || V == 3 ? fma_add(fma_add(off.x * off.x, off.y * off.y), off.z * off.z) : dot(off, off);
        miss = len2 - F(s.radius2);
        return active && miss <= F(0.f);
    }
    template <class Float, IdOrder order>
    RT_INLINE static void finish(const F& h, const F& miss, std::int32_t prim, const StagedRay<F>& r, Hit<F>& hit,
                                 const M& meets) {
        Base::finish<F, order>(h, miss, prim, r, hit, meets);
    }
};
RT_ISA_END
}  // namespace rt

simd::AlignedArray<float> ox{N}, oy{N}, oz{N}, dx{N}, dy{N}, dz{N}, t_min{N};
simd::AlignedArray<std::int32_t> flags{N};
Spheres spheres;
constexpr int variants = 5;
float out_t[variants][N];
std::int32_t out_id[variants][N];

/// The list scan of K over every packet, as BM_sphere_list64 runs it (active flags and t_min loaded).
template <class K>
__attribute__((noinline)) void scan(int slot) {
    for (int i = 0; i < N; i += W) {
        Ray<F> r;
        r.org = {F::load_aligned(ox.data() + i), F::load_aligned(oy.data() + i), F::load_aligned(oz.data() + i)};
        r.dir = {F::load_aligned(dx.data() + i), F::load_aligned(dy.data() + i), F::load_aligned(dz.data() + i)};
        r.t_min = F::load_aligned(t_min.data() + i);
        const M active = simd::float_mask<F>(I::load_aligned(flags.data() + i) != I(0));
        Hit<F> hit;
        closest_in_list_staged<K>(spheres, 0, r, hit, active);
        hit.t.store_unaligned(out_t[slot] + i);
        hit.prim.store_unaligned(out_id[slot] + i);
    }
}

int main(int argc, char** argv) {
    const double ghz = argc > 1 ? std::atof(argv[1]) : 3.1;
    // The spheres and rays of bench/kernels_bench.cpp (BM_primitive_list, make_rays(1.2, 3)).
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    for (int i = 0; i < 64; ++i) {
        const float x = u(rng) * 1.2f, y = u(rng) * 1.2f, z = -5.f - float(i) * 0.01f;
        spheres.add(x, y, z, 0.3f, 0);
    }
    std::mt19937 ray_rng(3);
    std::uniform_real_distribution<float> jitter(-0.05f, 0.05f), target(-1.2f, 1.2f);
    for (int k = 0; k < N; ++k) {
        ox[k] = jitter(ray_rng), oy[k] = jitter(ray_rng), oz[k] = jitter(ray_rng);
        const float x = target(ray_rng) - ox[k], y = target(ray_rng) - oy[k], z = -5.f - oz[k];
        const float len = std::sqrt(x * x + y * y + z * z);
        dx[k] = x / len, dy[k] = y / len, dz[k] = z / len, t_min[k] = 0.f, flags[k] = 1;
    }
    void (*runs[variants])() = {[] { scan<SphereKind>(0); }, [] { scan<VariantKind<1>>(1); },
                                [] { scan<VariantKind<2>>(2); }, [] { scan<VariantKind<3>>(3); },
                                [] { scan<VariantKind<4>>(4); }};
    const char* names[variants] = {"committed scan", "h sums as fma", "|off|^2 sums as fma", "both", "off subtractions as fma"};
    for (auto run : runs) run();
    for (int v = 1; v < variants; ++v)
        if (std::memcmp(out_t[v], out_t[0], sizeof out_t[0]) || std::memcmp(out_id[v], out_id[0], sizeof out_id[0])) {
            std::printf("%s: not the same hits\n", names[v]);
            return 1;
        }
    constexpr int rounds = 61, iterations = 100;
    std::vector<double> seconds[variants];
    for (int r = 0; r < rounds; ++r)
        for (int v = 0; v < variants; ++v) {
            const auto t0 = std::chrono::steady_clock::now();
            for (int k = 0; k < iterations; ++k) runs[v]();
            seconds[v].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
    const double tests = double(iterations) * N * double(spheres.size());
    for (int v = 0; v < variants; ++v) {
        std::sort(seconds[v].begin(), seconds[v].end());
        const double median = seconds[v][rounds / 2];
        std::printf("%-26s %.3f G tests/s  %.2f cycles per packet-sphere at %.2f GHz\n", names[v],
                    tests / median * 1e-9, median * ghz * 1e9 / (tests / W), ghz);
    }
}
