// Where the time of the ray-triangle probe loop goes: Kernels::triangle_hits runs the watertight
// test's per-ray setup (axis permutation, shear: three divisions) for every single-triangle call,
// which the renderer does once per traversal. This times setup + test (as the probe), the setup
// alone, the test with the setup hoisted, and the Cramer's-rule reference, on the same 1024 rays
// (half hit, random order), interleaved, best of 15 (docs/benchmarks.md, "What the time goes to").
// Built per ISA with the kernels' own flags when CMake is configured with -DRAYLANES_EXPERIMENTS=ON:
//
//   cmake --preset release -DRAYLANES_EXPERIMENTS=ON
//   cmake --build --preset release --target rt_experiment_triangle_loop_variants_avx512
//   build/release/experiments/triangle_loop_variants_avx512 3.1   # the core clock in GHz
#include "geometry/triangle.h"
#include "simd/aligned.h"
#include <chrono>
#include <cstdio>
#include <random>
#include <cmath>
#include <vector>
#include <cstdlib>
#include <functional>
#include <algorithm>
using namespace rt;
using F = simd::Batch<ARCH>;
constexpr int N = 1024, W = simd::lanes<F>;
simd::AlignedArray<float> ox{N}, oy{N}, oz{N}, dx{N}, dy{N}, dz{N}, T{N};
simd::AlignedArray<std::int32_t> P{N};
std::vector<TriangleRay<F>> prepared;
static Ray<F> ray_at(int i) { Ray<F> r; r.org = {F::load_aligned(ox.data()+i), F::load_aligned(oy.data()+i), F::load_aligned(oz.data()+i)};
  r.dir = {F::load_aligned(dx.data()+i), F::load_aligned(dy.data()+i), F::load_aligned(dz.data()+i)}; r.t_min = F(0.f); return r; }
__attribute__((noinline)) void full(const TriangleData& tri) {
  for (int i = 0; i < N; i += W) { Hit<F> h; h.t = F::load_aligned(T.data()+i); h.prim = simd::Int<F>::load_aligned(P.data()+i);
    (void)intersect(tri, 0, ray_at(i), h, simd::Mask<F>(true)); h.t.store_aligned(T.data()+i); h.prim.store_aligned(P.data()+i); } }
__attribute__((noinline)) void setup_only() {
  for (int i = 0; i < N; i += W) prepared[i / W] = prepare_triangle_ray(ray_at(i)); }
__attribute__((noinline)) void test_only(const TriangleData& tri) {
  for (int i = 0; i < N; i += W) { Hit<F> h; h.t = F::load_aligned(T.data()+i); h.prim = simd::Int<F>::load_aligned(P.data()+i);
    (void)intersect(tri, 0, prepared[i / W], h, simd::Mask<F>(true)); h.t.store_aligned(T.data()+i); h.prim.store_aligned(P.data()+i); } }
__attribute__((noinline)) void cramer(const TriangleData& tri) {
  for (int i = 0; i < N; i += W) { Hit<F> h; h.t = F::load_aligned(T.data()+i); h.prim = simd::Int<F>::load_aligned(P.data()+i);
    Ray<F> r = ray_at(i); Cramer<F> s = solve_cramer(tri, r);
    simd::Mask<F> a = s.valid && s.t > r.t_min && closer(h, s.t, 0);
    h.t = simd::select(a, s.t, h.t); h.prim = simd::select(a, simd::Int<F>(0), h.prim);
    h.t.store_aligned(T.data()+i); h.prim.store_aligned(P.data()+i); } }
int main(int argc, char** argv) {
  const double ghz = argc > 1 ? std::atof(argv[1]) : 3.1;
  prepared.resize(N / W);
  std::mt19937 rng(2); std::uniform_real_distribution<float> j(-0.05f, 0.05f), t(-1.f, 1.f);
  for (int i = 0; i < N; ++i) { ox[i]=j(rng); oy[i]=j(rng); oz[i]=j(rng);
    float x=t(rng)-ox[i], y=t(rng)-oy[i], z=-5.f-oz[i], l=std::sqrt(x*x+y*y+z*z); dx[i]=x/l; dy[i]=y/l; dz[i]=z/l; T[i]=INFINITY; P[i]=-1; }
  TriangleData tri{Float3{-1,-1,-5}, Float3{1,-1,-5}, Float3{0,1,-5}};
  std::vector<std::pair<const char*, std::function<void()>>> fns = {{"setup+watertight (as probe)", [&]{full(tri);}},
    {"setup only", []{setup_only();}}, {"watertight, setup hoisted", [&]{test_only(tri);}}, {"cramer (old)", [&]{cramer(tri);}}};
  setup_only();
  std::vector<double> best(fns.size(), 1e30);
  for (int r = 0; r < 15; ++r) for (size_t k = 0; k < fns.size(); ++k) {
    auto t0 = std::chrono::steady_clock::now();
    for (int c = 0; c < 3000; ++c) { fns[k].second(); asm volatile("" ::: "memory"); }
    best[k] = std::min(best[k], std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 3000); }
  for (size_t k = 0; k < fns.size(); ++k) std::printf("%-30s %6.2f G/s %6.1f cycles/packet\n", fns[k].first, N/best[k]/1e9, best[k]*ghz*1e9/(N/W));
}
