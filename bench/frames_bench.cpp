// Whole frames through rt::render, one thread: rays/s per scene x mode x ISA, with the lane
// utilisation of every bounce as counters (util_dN = live lanes / issued lanes at depth N;
// wavefront also pre_dN, the utilisation those rays would have had without compaction).
//
// Scenes are loaded from files relative to the working directory (the project root, as in the
// CTest smoke run) and shown at most `frame_width` pixels wide, keeping their aspect ratio and
// their own samples per pixel. A missing scene file is reported as a skipped benchmark.
// The Smoke set renders the built-in default scene tiny, so CTest can run it in well under a second.
// BM_frame_threads renders the same frames with 1 and 2 threads in wall time (`/t1`, `/t2`: their
// ratio is the thread scaling, docs/benchmarks.md "frames, session 5"), with the rendering threads'
// busy share of the render as the counter `thread_util`.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench/bench_common.h"
#include "render/renderer.h"
#include "scene/default_scene.h"
#include "scene/load.h"

namespace {

using rt::Mode;
using rt::simd::Isa;

constexpr int frame_width = 320;

/// A scene of the frame benchmarks: its benchmark name, the file, and (for assignment scenes
/// still being written) a word to look for in scenes/assignment/ if the file has another number.
struct SceneEntry {
    const char* name;
    const char* file;
    const char* keyword;
};

// Benchmark names must not contain "sphere" or "triangle": the CTest smoke filter
// (Smoke|sphere|triangle) would then run whole frames.
const SceneEntry frame_scenes[] = {
    {"showcase", "scenes/showcase.json", nullptr},
    {"shadows", "scenes/assignment/05_shadows.json", "shadow"},
    {"schlick_beer", "scenes/assignment/08_schlick_beer.json", "beer"},
    {"many_balls", "scenes/bench/many_spheres.json", nullptr},
    // Issue 10's small frame: 200 triangles, 4 spheres, 1 spp (fixed costs weigh most here).
    {"small_frame", "tests/data/frames/small_frame.json", nullptr},
};

/// `file`, or else the first scenes/assignment/*.json whose name contains `keyword`; "" if none.
std::string find_scene(const SceneEntry& e) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::is_regular_file(e.file, ec)) return e.file;
    if (e.keyword == nullptr) return "";
    std::vector<std::string> found;
    for (const auto& f : fs::directory_iterator("scenes/assignment", ec))
        if (f.path().extension() == ".json" && f.path().stem().string().find(e.keyword) != std::string::npos)
            found.push_back(f.path().generic_string());
    std::sort(found.begin(), found.end());
    return found.empty() ? "" : found.front();
}

/// Scales the image down to at most `width` pixels wide, keeping the aspect ratio.
void shrink(rt::Scene& scene, int width) {
    if (scene.camera.width <= width) return;
    const double aspect = double(scene.camera.height) / double(scene.camera.width);
    scene.camera.width = width;
    scene.camera.height = std::max(1, int(std::lround(width * aspect)));
}

/// A loaded, shrunk scene, or why it could not be loaded; loaded once per process.
struct LoadedScene {
    std::string path, error;
    rt::Scene scene;
};

const LoadedScene& load(const SceneEntry& e) {
    static std::map<std::string, std::unique_ptr<LoadedScene>> cache;
    std::unique_ptr<LoadedScene>& slot = cache[e.name];
    if (slot) return *slot;
    slot = std::make_unique<LoadedScene>();
    slot->path = find_scene(e);
    if (slot->path.empty()) {
        slot->error = std::string("missing scene file ") + e.file + " (run from the project root)";
        return *slot;
    }
    try {
        slot->scene = rt::load_scene_file(slot->path);
        shrink(slot->scene, frame_width);
    } catch (const std::exception& ex) {
        slot->error = ex.what();
    }
    return *slot;
}

std::uint64_t total_rays(const rt::RenderCounters& c) {
    std::uint64_t n = 0;
    for (const rt::BounceStats& b : c.bounces) n += b.rays + b.shadow_rays;
    return n;
}

/// Renders `scene` once per iteration; items = rays (primary + secondary + shadow).
void run_frames(benchmark::State& state, const rt::Scene& scene, Mode mode, Isa isa, const std::string& what,
                int threads = 1) {
    rt::RenderOptions options;
    options.mode = mode;
    options.isa = isa;
    options.threads = threads;
    rt::RenderResult last;
    for (auto _ : state) {
        last = rt::render(scene, options);
        benchmark::DoNotOptimize(last.image.rgb.data());
    }
    const std::uint64_t rays = total_rays(last.counters);
    if (rays == 0) {
        state.SkipWithError("the render traced no rays");
        return;
    }
    state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(rays));
    state.SetLabel(what + " " + std::to_string(scene.camera.width) + "x" + std::to_string(scene.camera.height) + "x" +
                   std::to_string(scene.render.samples) + " " + rt::mode_name(mode) + "/" +
                   rt::simd::isa_name(last.isa) + " x" + std::to_string(last.lanes) + ", rays/s");
    state.counters["rays_per_frame"] = double(rays);
    if (threads > 1) {
        double busy = 0;
        for (const rt::ThreadTime& t : last.thread_times) busy += t.busy_seconds;
        state.counters["thread_util"] = last.seconds > 0 ? busy / (last.seconds * double(threads)) : 0.0;
    }
    for (std::size_t d = 0; d < last.counters.bounces.size(); ++d) {
        const rt::BounceStats& b = last.counters.bounces[d];
        if (b.lanes_issued == 0) continue;
        const std::string depth = std::to_string(d);
        state.counters["util_d" + depth] = double(b.lanes_live) / double(b.lanes_issued);
        if (mode == Mode::wavefront && d > 0 && b.lanes_uncompacted > 0)
            state.counters["pre_d" + depth] = double(b.lanes_live) / double(b.lanes_uncompacted);
    }
}

void BM_frame(benchmark::State& state, const SceneEntry* entry, Mode mode, Isa isa) {
    if (!rt::bench::isa_available(state, isa)) return;
    const LoadedScene& s = load(*entry);
    if (!s.error.empty()) {
        state.SkipWithError(s.error.c_str());
        return;
    }
    run_frames(state, s.scene, mode, isa, s.path);
}

/// BM_frame with `threads` rendering threads.
void BM_frame_threads(benchmark::State& state, const SceneEntry* entry, Mode mode, Isa isa, int threads) {
    if (!rt::bench::isa_available(state, isa)) return;
    const LoadedScene& s = load(*entry);
    if (!s.error.empty()) {
        state.SkipWithError(s.error.c_str());
        return;
    }
    run_frames(state, s.scene, mode, isa, s.path, threads);
}

/// The built-in default scene (scenes/showcase.json as built in), 32 pixels wide, 1 sample.
void BM_Smoke_frame(benchmark::State& state, Mode mode, Isa isa) {
    if (!rt::bench::isa_available(state, isa)) return;
    static const LoadedScene smoke = [] {
        LoadedScene s;
        s.path = "<default>";
        try {
            s.scene = rt::parse_scene(rt::default_scene_json(), s.path);
            shrink(s.scene, 32);
            s.scene.render.samples = 1;
        } catch (const std::exception& ex) {
            s.error = ex.what();
        }
        return s;
    }();
    if (!smoke.error.empty()) {
        state.SkipWithError(smoke.error.c_str());
        return;
    }
    const rt::Scene& scene = smoke.scene;
    run_frames(state, scene, mode, isa, "<default>");
}

/// Every (mode, ISA) pair that differs: scalar mode is width 1 whatever the ISA, so it runs once.
std::vector<std::pair<Mode, Isa>> mode_isas() {
    std::vector<std::pair<Mode, Isa>> out{{Mode::scalar, Isa::scalar}};
    for (Mode mode : {Mode::packet, Mode::wavefront})
        for (Isa isa : rt::bench::all_isas) out.emplace_back(mode, isa);
    return out;
}

std::string suffix(Mode mode, Isa isa) {
    return mode == Mode::scalar ? "scalar" : std::string(rt::mode_name(mode)) + "/" + rt::simd::isa_name(isa);
}

void register_frames() {
    for (const SceneEntry& e : frame_scenes)
        for (auto [mode, isa] : mode_isas())
            benchmark::RegisterBenchmark(("BM_frame/" + std::string(e.name) + "/" + suffix(mode, isa)).c_str(),
                                         BM_frame, &e, mode, isa)
                ->Unit(benchmark::kMillisecond);
    // Thread scaling: each mode at the widest ISA this CPU runs, 1 and 2 threads, wall time.
    const Isa best = rt::simd::best_isa();
    for (const SceneEntry& e : frame_scenes)
        for (Mode mode : {Mode::scalar, Mode::packet, Mode::wavefront})
            for (int threads : {1, 2})
                benchmark::RegisterBenchmark(("BM_frame_threads/" + std::string(e.name) + "/" +
                                              suffix(mode, mode == Mode::scalar ? Isa::scalar : best) + "/t" +
                                              std::to_string(threads))
                                                 .c_str(),
                                             BM_frame_threads, &e, mode, mode == Mode::scalar ? Isa::scalar : best,
                                             threads)
                    ->Unit(benchmark::kMillisecond)
                    ->UseRealTime();
    for (auto [mode, isa] : mode_isas())
        benchmark::RegisterBenchmark(("BM_Smoke_frame/" + suffix(mode, isa)).c_str(), BM_Smoke_frame, mode, isa)
            ->Unit(benchmark::kMicrosecond);
}

const bool registered = (register_frames(), true);

}  // namespace
