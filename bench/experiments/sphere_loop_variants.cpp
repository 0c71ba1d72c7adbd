// Where the time of the ray-sphere probe loop goes: the loop of Kernels::sphere_hits (probe_hits +
// intersect) against variants that each drop one piece, all on the same 1024 rays (half hit, in
// random order), interleaved, best of 15 (docs/benchmarks.md, "What the time goes to"). Built per ISA
// with the kernels' own flags when CMake is configured with -DRAYLANES_EXPERIMENTS=ON:
//
//   cmake --preset release -DRAYLANES_EXPERIMENTS=ON
//   cmake --build --preset release --target rt_experiment_sphere_loop_variants_avx512
//   build/release/experiments/sphere_loop_variants_avx512 3.1   # the core clock in GHz, for cycles per packet
//
// (_avx2 and _sse42 likewise; ARCH is the xsimd architecture of that ISA's kernels.)
// "probe loop" and "bare" compute what the kernel in src/geometry/sphere.h computes (whichever
// discriminant it has); the hand-written loops show both discriminants with the constants hoisted;
// "- sqrt" and "- tie rule" are cost attributions, not correct ray-sphere tests.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <vector>

#include "geometry/sphere.h"
#include "simd/aligned.h"

using namespace rt;
using F = simd::Batch<ARCH>;
using M = simd::Mask<F>;
using I = simd::Int<F>;
constexpr int N = 1024, W = simd::lanes<F>;
simd::AlignedArray<float> ox{N}, oy{N}, oz{N}, dx{N}, dy{N}, dz{N}, T{N};
simd::AlignedArray<std::int32_t> P{N}, A{N};
volatile int runtime_count = N;

Ray<F> ray_at(int i) {
    Ray<F> r;
    r.org = {F::load_aligned(ox.data() + i), F::load_aligned(oy.data() + i), F::load_aligned(oz.data() + i)};
    r.dir = {F::load_aligned(dx.data() + i), F::load_aligned(dy.data() + i), F::load_aligned(dz.data() + i)};
    r.t_min = F(0.f);
    return r;
}

/// As Kernels::sphere_hits: partial-packet mask, active flags, hit record load, masked stores.
__attribute__((noinline)) void probe_loop(const SphereData& s) {
    const int n = runtime_count;
    for (int i = 0; i < n; i += W) {
        const M active = simd::first_lanes<F>(n - i) && simd::float_mask<F>(I::load_aligned(A.data() + i) != I(0));
        Hit<F> hit;
        hit.t = F::load_aligned(T.data() + i);
        hit.prim = I::load_aligned(P.data() + i);
        (void)intersect(s, 0, ray_at(i), hit, active);
        simd::store<F>(T.data() + i, hit.t, active);
        simd::store<F>(P.data() + i, hit.prim, active);
    }
}

/// The same intersect, full packets only: no partial/active masks, plain stores.
__attribute__((noinline)) void bare(const SphereData& s) {
    for (int i = 0; i < N; i += W) {
        Hit<F> hit;
        hit.t = F::load_aligned(T.data() + i);
        hit.prim = I::load_aligned(P.data() + i);
        (void)intersect(s, 0, ray_at(i), hit, M(true));
        hit.t.store_aligned(T.data() + i);
        hit.prim.store_aligned(P.data() + i);
    }
}

/// Hand-written bare kernel; flags drop one piece each.
enum : int { no_branch = 1, no_sqrt = 2, simple_closer = 4, robust_disc = 8 };
template <int Flags>
__attribute__((noinline)) void variant(const SphereData& s) {
    const F cx(s.center.x), cy(s.center.y), cz(s.center.z), r2(s.radius * s.radius);
    for (int i = 0; i < N; i += W) {
        const Ray<F> r = ray_at(i);
        F ht = F::load_aligned(T.data() + i);
        I hp = I::load_aligned(P.data() + i);
        const F ocx = cx - r.org.x, ocy = cy - r.org.y, ocz = cz - r.org.z;
        const F h = r.dir.x * ocx + r.dir.y * ocy + r.dir.z * ocz;
        F disc;
        if constexpr (Flags & robust_disc) {  // r^2 - |oc - h d|^2 (Ray Tracing Gems ch. 7)
            const F px = ocx - r.dir.x * h, py = ocy - r.dir.y * h, pz = ocz - r.dir.z * h;
            disc = r2 - (px * px + py * py + pz * pz);
        } else {  // the textbook h^2 - (|oc|^2 - r^2)
            disc = h * h - ((ocx * ocx + ocy * ocy + ocz * ocz) - r2);
        }
        const M act = disc >= F(0.f);
        if constexpr (!(Flags & no_branch))
            if (!xsimd::any(act)) continue;
        const F root = (Flags & no_sqrt) ? disc : xsimd::sqrt((Flags & robust_disc) ? xsimd::max(disc, F(0.f)) : disc);
        const F near = h - root;
        const F t = xsimd::select(near > F(0.f), near, h + root);
        M better;
        if constexpr (Flags & simple_closer) better = act && t > F(0.f) && t < ht;
        else better = act && t > F(0.f) && ((t < ht) || ((t == ht) && xsimd::bool_cast(I(0) < hp)));
        xsimd::select(better, t, ht).store_aligned(T.data() + i);
        xsimd::select(xsimd::bool_cast(better), I(0), hp).store_aligned(P.data() + i);
    }
}

/// Four packets per iteration, no early exit: more independent work in each block.
__attribute__((noinline)) void four_packets(const SphereData& s) {
    const F cx(s.center.x), cy(s.center.y), cz(s.center.z), r2(s.radius * s.radius);
    for (int i0 = 0; i0 < N; i0 += 4 * W) {
        F t[4], ht[4];
        I hp[4];
        M act[4];
        for (int u = 0; u < 4; ++u) {
            const int i = i0 + u * W;
            const Ray<F> r = ray_at(i);
            ht[u] = F::load_aligned(T.data() + i);
            hp[u] = I::load_aligned(P.data() + i);
            const F ocx = cx - r.org.x, ocy = cy - r.org.y, ocz = cz - r.org.z;
            const F h = r.dir.x * ocx + r.dir.y * ocy + r.dir.z * ocz;
            const F disc = h * h - ((ocx * ocx + ocy * ocy + ocz * ocz) - r2);
            act[u] = disc >= F(0.f);
            const F root = xsimd::sqrt(disc), near = h - root;
            t[u] = xsimd::select(near > F(0.f), near, h + root);
        }
        for (int u = 0; u < 4; ++u) {
            const M better = act[u] && t[u] > F(0.f) &&
                             ((t[u] < ht[u]) || ((t[u] == ht[u]) && xsimd::bool_cast(I(0) < hp[u])));
            xsimd::select(better, t[u], ht[u]).store_aligned(T.data() + i0 + u * W);
            xsimd::select(xsimd::bool_cast(better), I(0), hp[u]).store_aligned(P.data() + i0 + u * W);
        }
    }
}

int main(int argc, char** argv) {
    const double ghz = argc > 1 ? std::atof(argv[1]) : 3.1;
    std::mt19937 rng(1);
    const float s = std::sqrt(3.14159265f / 2.f);
    std::uniform_real_distribution<float> jitter(-0.05f, 0.05f), target(-s, s);
    for (int i = 0; i < N; ++i) {
        ox[i] = jitter(rng), oy[i] = jitter(rng), oz[i] = jitter(rng);
        const float x = target(rng) - ox[i], y = target(rng) - oy[i], z = -5.f - oz[i];
        const float l = std::sqrt(x * x + y * y + z * z);
        dx[i] = x / l, dy[i] = y / l, dz[i] = z / l;
        A[i] = 1, T[i] = INFINITY, P[i] = -1;
    }
    const SphereData sp{Float3{0, 0, -5}, 1.f};
    const std::vector<std::pair<const char*, std::function<void()>>> runs = {
        {"probe loop (as sphere_hits)", [&] { probe_loop(sp); }},
        {"bare (full packets)", [&] { bare(sp); }},
        {"hand-written bare (textbook disc)", [&] { variant<0>(sp); }},
        {"hand-written bare (robust disc)", [&] { variant<robust_disc>(sp); }},
        {"  - early-exit branch", [&] { variant<no_branch>(sp); }},
        {"  - sqrt (cost only)", [&] { variant<no_sqrt>(sp); }},
        {"  - tie rule (cost only)", [&] { variant<simple_closer>(sp); }},
        {"4 packets/iteration, no branch", [&] { four_packets(sp); }},
    };
    std::vector<double> best(runs.size(), 1e30);
    for (int rep = 0; rep < 15; ++rep)
        for (std::size_t k = 0; k < runs.size(); ++k) {
            const auto t0 = std::chrono::steady_clock::now();
            for (int c = 0; c < 3000; ++c) {
                runs[k].second();
                asm volatile("" ::: "memory");
            }
            const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 3000;
            best[k] = std::min(best[k], s);
        }
    std::printf("%d lanes; cycles at %.2f GHz\n", W, ghz);
    for (std::size_t k = 0; k < runs.size(); ++k)
        std::printf("%-36s %6.2f G tests/s %6.1f cycles/packet\n", runs[k].first, N / best[k] / 1e9,
                    best[k] * ghz * 1e9 / (N / W));
}
