// BVH build speed without Embree: the binary SAH build, its collapse into the 8-wide tree, and both, primitives/s.
//
// BM_BuildCollapse/<scene>/<threads>  rt::build_bvh + rt::collapse_bvh (what a render pays)
// BM_BuildBinary/<scene>/<threads>    rt::build_bvh only
// BM_Collapse/<scene>/<threads>       rt::collapse_bvh only, of a tree built once
//
// Scenes: terrain1M (708^2 x 2 = 1,002,528 triangles) and terrain64k (180^2 x 2 = 64,800), the
// heightfields of bench/bench_scenes.h. One thread: CPU time; two threads: wall-clock time
// (UseRealTime). Names avoid the CTest smoke filter's words (Smoke|sphere|triangle).
#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>

#include "bench/bench_scenes.h"
#include "bvh/bvh.h"
#include "bvh/wide.h"

namespace {

struct BuildScene {
    const char* name;
    int cells;
};
constexpr BuildScene build_scenes[] = {{"terrain1M", 708}, {"terrain64k", 180}};

/// The scene, generated once per process.
const rt::Scene& scene_of(const BuildScene& spec) {
    static std::map<std::string, rt::bench::BenchScene> made;
    auto it = made.find(spec.name);
    if (it == made.end()) it = made.emplace(spec.name, rt::bench::terrain_scene(spec.name, spec.cells)).first;
    return it->second.scene;
}

std::int64_t prims_of(const rt::Scene& s) { return std::int64_t(s.spheres.size() + s.triangles.size()); }

/// Page faults of the process so far (minor and major): fresh memory's first touches.
double faults_so_far() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_minflt + u.ru_majflt);
}

void finish(benchmark::State& state, const rt::Scene& s, const rt::BvhStats& stats, const std::string& what,
            double faults_before) {
    state.counters["faults"] = (faults_so_far() - faults_before) / double(std::max<std::int64_t>(1, state.iterations()));
    state.SetItemsProcessed(std::int64_t(state.iterations()) * prims_of(s));
    state.counters["prims"] = double(prims_of(s));
    state.counters["nodes"] = double(stats.nodes);
    state.counters["sah_cost"] = stats.sah_cost;
    state.SetLabel(what + ", prims/s");
}

void BM_BuildCollapse(benchmark::State& state, const BuildScene& spec, int threads) {
    const rt::Scene& s = scene_of(spec);
    rt::BvhStats stats;
    const double faults = faults_so_far();
    for (auto _ : state) {
        const rt::Bvh bvh = rt::build_bvh(s.primitives(), threads);
        const rt::WideBvh wide = rt::collapse_bvh(bvh, s.primitives(), threads);
        stats = bvh.stats;
        benchmark::DoNotOptimize(wide.nodes.data());
    }
    finish(state, s, stats, "build_bvh + collapse_bvh, " + std::to_string(threads) + " thread(s)", faults);
}

void BM_BuildBinary(benchmark::State& state, const BuildScene& spec, int threads) {
    const rt::Scene& s = scene_of(spec);
    rt::BvhStats stats;
    const double faults = faults_so_far();
    for (auto _ : state) {
        const rt::Bvh bvh = rt::build_bvh(s.primitives(), threads);
        stats = bvh.stats;
        benchmark::DoNotOptimize(bvh.nodes.data());
    }
    finish(state, s, stats, "build_bvh, " + std::to_string(threads) + " thread(s)", faults);
}

void BM_Collapse(benchmark::State& state, const BuildScene& spec, int threads) {
    const rt::Scene& s = scene_of(spec);
    const rt::Bvh bvh = rt::build_bvh(s.primitives(), threads);
    const double faults = faults_so_far();
    for (auto _ : state) {
        const rt::WideBvh wide = rt::collapse_bvh(bvh, s.primitives(), threads);
        benchmark::DoNotOptimize(wide.nodes.data());
    }
    finish(state, s, bvh.stats, "collapse_bvh, " + std::to_string(threads) + " thread(s)", faults);
}

[[maybe_unused]] const bool registered = [] {
    for (const BuildScene& spec : build_scenes) {
        const std::string scene = spec.name;
        for (const int threads : {1, 2}) {
            const std::string suffix = "/" + scene + "/" + std::to_string(threads);
            auto* a = benchmark::RegisterBenchmark(("BM_BuildCollapse" + suffix).c_str(), BM_BuildCollapse, spec, threads);
            auto* b = benchmark::RegisterBenchmark(("BM_BuildBinary" + suffix).c_str(), BM_BuildBinary, spec, threads);
            auto* c = benchmark::RegisterBenchmark(("BM_Collapse" + suffix).c_str(), BM_Collapse, spec, threads);
            for (auto* r : {a, b, c}) {
                r->Unit(benchmark::kMillisecond);
                if (threads > 1) r->UseRealTime();
            }
        }
    }
    return true;
}();

}  // namespace
