// Whole renders: every scene, every mode, every ISA the CPU has, 1 and 2 threads, bit for bit.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "render/renderer.h"
#include "scene/load.h"
#include "test_util.h"

namespace {

using rt::test::render_with;

using rt::Mode;
using rt::simd::Isa;

/// Every scene file under scenes/, in a fixed order.
std::vector<std::string> all_scene_files() {
    std::vector<std::string> files;
    for (const auto& e : std::filesystem::recursive_directory_iterator(RT_SOURCE_DIR "/scenes"))
        if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    return files;
}

/// A small version of `scene`: the image scaled down to about `pixels` wide, samples capped at 4.
void shrink(rt::Scene& scene, int pixels) {
    const double aspect = double(scene.camera.height) / double(scene.camera.width);
    scene.camera.width = pixels;
    scene.camera.height = std::max(1, int(std::lround(pixels * aspect)));
    if (scene.render.samples > 4) scene.render.samples = 4;
}

/// Index of the first float whose bits differ, or -1.
long first_difference(const rt::Image& a, const rt::Image& b) {
    if (a.rgb.size() != b.rgb.size()) return 0;
    for (std::size_t i = 0; i < a.rgb.size(); ++i)
        if (std::memcmp(&a.rgb[i], &b.rgb[i], sizeof(float)) != 0) return long(i);
    return -1;
}

std::uint64_t total_rays(const rt::RenderResult& r) {
    std::uint64_t n = 0;
    for (const rt::BounceStats& b : r.counters.bounces) n += b.rays + b.shadow_rays;
    return n;
}

}  // namespace

TEST_CASE("every scene renders the same bits in every mode, ISA and thread count", "[render][image]") {
    const std::vector<std::string> files = all_scene_files();
    REQUIRE(!files.empty());
    for (const std::string& file : files) {
        rt::Scene scene = rt::load_scene_file(file);
        shrink(scene, 40);
        // One BVH per scene, shared by all renders (the build itself is tested in bvh_test).
        const rt::SceneData data = rt::make_scene_data(scene, 2);
        const rt::RenderResult reference = render_with(scene, Mode::scalar, Isa::scalar, 1, &data);
        for (Isa isa : rt::simd::built_isas()) {
            if (!rt::simd::cpu_supports(isa)) {
                WARN("skipping " << rt::simd::isa_name(isa) << ": this CPU lacks it");
                continue;
            }
            for (Mode mode : {Mode::packet, Mode::wavefront}) {
                for (int threads : {1, 2}) {
                    const rt::RenderResult r = render_with(scene, mode, isa, threads, &data);
                    INFO(file << " mode " << rt::mode_name(mode) << " isa " << rt::simd::isa_name(isa) << " threads "
                              << threads);
                    const long at = first_difference(reference.image, r.image);
                    if (at >= 0) {
                        FAIL_CHECK("pixel " << at / 3 << " channel " << at % 3 << ": scalar " << reference.image.rgb[std::size_t(at)]
                                      << " vs " << r.image.rgb[std::size_t(at)]);
                    }
                    CHECK(total_rays(r) == total_rays(reference));
                }
            }
        }
    }
}

TEST_CASE("the same render twice is identical, and the scalar mode ignores the thread count", "[render]") {
    rt::Scene scene = rt::load_scene_file(RT_SOURCE_DIR "/scenes/showcase.json");
    shrink(scene, 48);
    const rt::RenderResult a = render_with(scene, Mode::scalar, Isa::scalar, 1);
    const rt::RenderResult b = render_with(scene, Mode::scalar, Isa::scalar, 2);
    CHECK(first_difference(a.image, b.image) == -1);
    // A different seed moves the jittered samples: the image changes.
    scene.render.seed = 7;
    const rt::RenderResult c = render_with(scene, Mode::scalar, Isa::scalar, 1);
    CHECK(first_difference(a.image, c.image) != -1);
}

namespace {

/// A scene built by hand: `spheres` as (x, y, z, r, material) and the camera at the origin looking down -z.
rt::Scene hand_scene(std::vector<rt::Material> materials, std::vector<std::array<float, 5>> spheres) {
    rt::Scene s;
    s.path = "<test>";
    s.camera.eye = {0, 0, 0};
    s.camera.look_at = {0, 0, -1};
    s.camera.up = {0, 1, 0};
    s.camera.fov_y = 60;
    s.camera.width = 16;
    s.camera.height = 12;
    s.render.samples = 1;
    s.render.sampler = rt::Sampler::center;
    s.render.max_depth = 5;
    s.render.background = {0.25f, 0.5f, 0.75f};
    s.render.ambient = {0.1f, 0.1f, 0.1f};
    s.materials = std::move(materials);
    for (const auto& sp : spheres) {
        s.spheres.add(sp[0], sp[1], sp[2], sp[3], std::uint32_t(sp[4]));
    }
    return s;
}

rt::Material glass(float ior) {
    rt::Material m;
    m.name = "glass";
    m.type = rt::MaterialType::dielectric;
    m.ior = ior;
    m.fresnel = rt::Fresnel::schlick;
    return m;
}

}  // namespace

TEST_CASE("a tile whose rays all miss is background only, and one bounce ends the loop", "[render][wavefront]") {
    rt::Scene scene = hand_scene({glass(1.5f)}, {{0, 0, 10, 1, 0}});  // behind the camera
    for (Isa isa : rt::simd::built_isas()) {
        if (!rt::simd::cpu_supports(isa)) continue;
        const rt::RenderResult r = render_with(scene, Mode::wavefront, isa, 1);
        for (std::size_t i = 0; i < r.image.rgb.size(); i += 3) {
            REQUIRE(r.image.rgb[i] == Approx(0.25f).epsilon(1e-6));
            REQUIRE(r.image.rgb[i + 1] == Approx(0.5f).epsilon(1e-6));
            REQUIRE(r.image.rgb[i + 2] == Approx(0.75f).epsilon(1e-6));
        }
        // Only primary rays were traced: the empty next queue ended the bounce loop.
        std::uint64_t deeper = 0;
        for (std::size_t d = 1; d < r.counters.bounces.size(); ++d) deeper += r.counters.bounces[d].rays;
        CHECK(r.counters.bounces.at(0).rays == 16u * 12u);
        CHECK(deeper == 0);
    }
}

TEST_CASE("queues never overflow when every ray hits glass at every depth", "[render][wavefront]") {
    // The camera sits inside a clear glass sphere inside another: every ray splits in two at
    // every hit (reflect + refract, or TIR), so depth d holds up to 2^d rays per primary ray.
    rt::Scene scene = hand_scene({glass(1.5f), glass(1.2f)}, {{0, 0, 0, 3, 0}, {0, 0, 0, 6, 1}});
    scene.render.max_depth = 9;
    scene.render.min_weight = 0.f;
    scene.camera.width = 24;
    scene.camera.height = 24;
    const rt::RenderResult reference = render_with(scene, Mode::scalar, Isa::scalar, 1);
    // Depth 9 of a full binary tree: far more rays than one queue chunk.
    REQUIRE(reference.counters.bounces.size() >= 10);
    CHECK(reference.counters.bounces[9].rays > 20000u);
    for (Isa isa : rt::simd::built_isas()) {
        if (!rt::simd::cpu_supports(isa)) continue;
        const rt::RenderResult r = render_with(scene, Mode::wavefront, isa, 2);
        INFO("isa " << rt::simd::isa_name(isa));
        CHECK(first_difference(reference.image, r.image) == -1);
        for (std::size_t d = 0; d < reference.counters.bounces.size(); ++d)
            CHECK(r.counters.bounces[d].rays == reference.counters.bounces[d].rays);
        // Compaction keeps lanes full: every bounce but a few partial packets is live.
        CHECK(double(r.counters.bounces[5].lanes_live) / double(r.counters.bounces[5].lanes_issued) > 0.9);
    }
}

#include "render/queue.h"

TEST_CASE("push compacts kept rays into a queue with every field intact", "[render][wavefront]") {
    rt::RayQueue q;
    q.reserve(64);
    // Width 1: push each ray under its own keep flag; the SIMD widths use the same push over
    // simd::compress_store, whose every mask pattern is tested in simd_test.
    int kept = 0;
    for (int i = 0; i < 40; ++i) {
        rt::PathRay<float> r;
        const float f = float(i);
        r.ray.org = {f, f + 0.25f, f + 0.5f};
        r.ray.dir = {-f, 2 * f, 0.125f * f};
        r.weight = {f / 64, f / 32, f / 16};
        r.medium = {f * 3, f * 5, f * 7};
        r.pixel = 1000 + i;
        const bool keep = i % 3 != 1;
        CHECK(rt::push(q, r, keep) == (keep ? 1 : 0));
        kept += keep;
    }
    REQUIRE(q.size == kept);
    int slot = 0;
    for (int i = 0; i < 40; ++i) {
        if (i % 3 == 1) continue;
        const rt::PathRay<float> r = rt::load_ray<float>(q, slot++);
        const float f = float(i);
        CHECK(r.ray.org.x == f);
        CHECK(r.ray.org.z == f + 0.5f);
        CHECK(r.ray.dir.y == 2 * f);
        CHECK(r.weight.z == f / 16);
        CHECK(r.medium.y == f * 5);
        CHECK(r.pixel == 1000 + i);
    }
}

TEST_CASE("progress on two threads sums both threads' rows, never goes backwards and ends at 1", "[render][progress]") {
    // Two 16 x 16 tiles (32 x 16 pixels), one per thread, 2048 samples each through the glass
    // sphere of many_samples.json in scalar mode: about 1.2 s of work here, so the ticker (every
    // 250 ms) reports while both threads render. Each thread counts its own rows of pixel blocks
    // (scalar: 16 pixel-samples a row), so every report is a multiple of 16 of 32 * 16 * 2048 = 2^20.
    rt::Scene scene = rt::load_scene_file(RT_SOURCE_DIR "/tests/data/work_bound/many_samples.json");
    scene.camera.width = 32;
    scene.camera.height = 16;
    scene.render.samples = 2048;
    std::vector<double> reports;
    rt::RenderOptions options;
    options.mode = Mode::scalar;
    options.isa = Isa::scalar;
    options.threads = 2;
    options.progress = [&](double f) { reports.push_back(f); };
    const rt::RenderResult r = rt::render(scene, options);
    REQUIRE(r.thread_times.size() == 2);
    CHECK(r.thread_times[0].tiles + r.thread_times[1].tiles == 2);
    REQUIRE_FALSE(reports.empty());
    CHECK(reports.back() == 1.0);
    CHECK(std::is_sorted(reports.begin(), reports.end()));
    const double total = 32.0 * 16.0 * 2048.0;
    for (double f : reports) {
        INFO(f);
        CHECK(f >= 0.0);
        CHECK(f <= 1.0);
        CHECK(std::fmod(f * total, 16.0) == 0.0);
    }
    const auto partial = std::count_if(reports.begin(), reports.end(), [](double f) { return f > 0 && f < 1; });
    CHECK(partial >= 1);
}
