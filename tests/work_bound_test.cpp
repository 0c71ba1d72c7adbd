// Bounded work and memory on hostile scenes: the rays-per-sample bound, the samples range, progress, memory checks.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "render/work_bound.h"
#include "scene/load.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

using rt::test::CliRun;
using rt::test::run_raylanes;
using rt::test::scratch_dir;
using rt::test::file_bytes;

const std::string data_dir = std::string(RT_SOURCE_DIR) + "/tests/data/work_bound/";

bool one_error_line(const std::string& err) {
    return err.rfind("raylanes: error: ", 0) == 0 && std::count(err.begin(), err.end(), '\n') == 1;
}

/// A scene of one sphere of material `m`, for the bound's arithmetic.
rt::Scene one_sphere(const rt::Material& m, int max_depth, float min_weight) {
    rt::Scene s;
    s.path = "test.json";
    s.camera.width = 8;
    s.camera.height = 8;
    s.render.max_depth = max_depth;
    s.render.min_weight = min_weight;
    s.materials.push_back(m);
    s.spheres.add(0.f, 0.f, 0.f, 1.f, 0);
    return s;
}

rt::Material material(rt::MaterialType type, float km = 0.f) {
    rt::Material m;
    m.name.assign(1, 'm');  // not = "m": g++ 12 -Wrestrict false positive on that assignment
    m.type = type;
    m.km = {km, km, km};
    return m;
}

}  // namespace

TEST_CASE("work bound: only dielectrics split the ray tree", "[work_bound]") {
    // A mirror spawns one ray per hit: one ray per depth whatever min_weight is.
    CHECK(rt::work_bound(one_sphere(material(rt::MaterialType::mirror, 0.9f), 1000, 0.f)).rays_per_sample == 1001);
    // A phong material without km spawns nothing.
    CHECK(rt::work_bound(one_sphere(material(rt::MaterialType::phong), 1000, 0.f)).rays_per_sample == 1);
    // Flat shading stops at the primary hit.
    rt::Scene flat = one_sphere(material(rt::MaterialType::dielectric), 1000, 0.f);
    flat.render.shading = rt::Shading::flat;
    CHECK(rt::work_bound(flat).rays_per_sample == 1);
    // A dielectric with min_weight 0: the full binary tree, 2^(max_depth + 1) - 1 rays.
    const rt::WorkBound full = rt::work_bound(one_sphere(material(rt::MaterialType::dielectric), 10, 0.f));
    CHECK(full.rays_per_sample == 2047);
    CHECK(full.depths == 11);
    CHECK(full.splits);
}

TEST_CASE("work bound: min_weight caps the rays per depth at 3 / min_weight unless km > 1", "[work_bound]") {
    // Depths 1..11 double (2 .. 2048); from depth 12 on, floor(3 * 1.01 * 1024) = 3102 per depth.
    const rt::WorkBound b = rt::work_bound(one_sphere(material(rt::MaterialType::dielectric), 1000, 1.f / 1024.f));
    CHECK(b.rays_per_sample == 1 + 4094 + 989.0 * 3102);
    // min_weight above any weight: nothing but the primary ray passes.
    CHECK(rt::work_bound(one_sphere(material(rt::MaterialType::dielectric), 1000, 4.f)).rays_per_sample == 1);
}

TEST_CASE("work bound: the amplifier is found only through objects that use it", "[work_bound]") {
    rt::Scene s = one_sphere(material(rt::MaterialType::dielectric), 20, 1.f / 1024.f);
    s.materials.push_back(material(rt::MaterialType::mirror, 1.5f));
    s.materials.back().name = "hot";
    CHECK(rt::work_bound(s).amplifier.empty());
    s.spheres.add(3.f, 0.f, 0.f, 1.f, 1);
    const rt::WorkBound b = rt::work_bound(s);
    CHECK(b.amplifier == "hot");
    CHECK(b.rays_per_sample == double((1 << 21) - 1));
}

TEST_CASE("work bound: a scene over the limit is refused with exit code 2, naming the keys", "[work_bound]") {
    const rt::Scene s = rt::load_scene_file(data_dir + "nested_glass.json");
    try {
        rt::check_work_bound(s);
        FAIL("expected rt::Error");
    } catch (const rt::Error& e) {
        const std::string what = e.what();
        INFO(what);
        CHECK(e.exit_code() == 2);
        CHECK(what.find("render.max_depth = 1000") != std::string::npos);
        CHECK(what.find("render.min_weight = 0") != std::string::npos);
        CHECK(what.find("about 2^1001 rays per sample") != std::string::npos);
        CHECK(what.find("render.max_rays_per_sample") != std::string::npos);
    }
    // 2^17 - 1 = 131071 closest-hit rays, and one shadow ray per hit (one point light): 262142.
    rt::Scene raised = rt::load_scene_file(data_dir + "nested_glass_16_raised.json");
    CHECK(raised.render.max_rays_per_sample == 262142);
    CHECK(rt::work_bound(raised).total_rays_per_sample() == 262142);
    CHECK_NOTHROW(rt::check_work_bound(raised));
    raised.render.max_rays_per_sample = 262141;
    CHECK_THROWS_AS(rt::check_work_bound(raised), rt::Error);
}

TEST_CASE("work bound: shadow rays count, one per light and samples per area light", "[work_bound]") {
    // One phong sphere (no km: the primary ray alone), a point light and an area light of n samples:
    // each hit casts 1 + n shadow rays, so a sample is at most 1 * (1 + 1 + n) rays.
    rt::Scene s = one_sphere(material(rt::MaterialType::phong), 5, 1.f / 1024.f);
    rt::Light point;
    s.lights.push_back(point);
    rt::Light area;
    area.type = rt::LightType::area;
    area.samples = 256 * 256;  // 65536
    s.lights.push_back(area);
    rt::WorkBound b = rt::work_bound(s);
    CHECK(b.rays_per_sample == 1);
    CHECK(b.shadow_rays_per_hit == 65537);
    CHECK(b.total_rays_per_sample() == 65538);
    // Over the default limit of 65536 by the lights alone: refused, saying so.
    try {
        rt::check_work_bound(s);
        FAIL("expected rt::Error");
    } catch (const rt::Error& e) {
        const std::string what = e.what();
        INFO(what);
        CHECK(e.exit_code() == 2);
        CHECK(what.find("up to 65537 shadow rays per hit") != std::string::npos);
        CHECK(what.find("65538 rays per sample") != std::string::npos);
    }
    // 255 x 255 area samples: 1 * (1 + 1 + 65025) = 65027 <= 65536.
    s.lights.back().samples = 255 * 255;
    CHECK(rt::work_bound(s).total_rays_per_sample() == 65027);
    CHECK_NOTHROW(rt::check_work_bound(s));
    // Shadows off, or flat shading: no shadow rays at all.
    s.lights.push_back(point);
    s.render.shadows = false;
    CHECK(rt::work_bound(s).shadow_rays_per_hit == 0);
    s.render.shadows = true;
    s.render.shading = rt::Shading::flat;
    CHECK(rt::work_bound(s).shadow_rays_per_hit == 0);
    // A mirror at max_depth 5: 6 closest-hit rays, each hit casting 2 shadow rays: 18.
    rt::Scene m = one_sphere(material(rt::MaterialType::mirror, 0.5f), 5, 0.f);
    m.lights = {point, point};
    CHECK(rt::work_bound(m).total_rays_per_sample() == 18);
}

TEST_CASE("nested glass at max_depth 1000 and min_weight 0 ends at once with exit 2 and no image", "[work_bound][cli]") {
    const fs::path dir = scratch_dir("work_bound_nested");
    // Without the bound this render runs for hours; `timeout` turns a hang into a failure.
    const CliRun r = run_raylanes("render '" + data_dir + "nested_glass.json' -o out.png", dir, "timeout 60");
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(one_error_line(r.err));
    CHECK(r.err.find("render.max_depth") != std::string::npos);
    CHECK(r.err.find("render.min_weight") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "out.png"));
}

TEST_CASE("the rays-per-sample limit is raised by the scene key or the flag", "[work_bound][cli]") {
    const fs::path dir = scratch_dir("work_bound_raise");
    const std::string scene = "'" + data_dir + "nested_glass_16.json' --width 2 --height 2 --quiet";
    const CliRun refused = run_raylanes("render " + scene + " -o a.png", dir, "timeout 60");
    INFO(refused.err);
    CHECK(refused.exit_code == 2);
    CHECK(refused.err.find("131071 rays per sample") != std::string::npos);
    // 131071 closest-hit rays and a shadow ray per hit: 262142 rays per sample in all.
    CHECK(run_raylanes("render " + scene + " -o b.png --max-rays-per-sample 262142", dir, "timeout 120").exit_code == 0);
    CHECK(run_raylanes("render " + scene + " -o c.png --max-rays-per-sample 262141", dir).exit_code == 2);
    CHECK(run_raylanes("render " + scene + " -o d.png --max-rays-per-sample 0", dir).exit_code == 2);
    const CliRun key = run_raylanes("render '" + data_dir + "nested_glass_16_raised.json' --width 2 --height 2 --quiet -o e.png",
                             dir, "timeout 120");
    INFO(key.err);
    CHECK(key.exit_code == 0);
    CHECK(file_bytes(dir / "b.png") == file_bytes(dir / "e.png"));
}

TEST_CASE("a deep glass tree under the limit renders the same bytes in every mode", "[work_bound][cli]") {
    const fs::path dir = scratch_dir("work_bound_modes");
    for (const char* mode : {"scalar", "packet", "wavefront"}) {
        const CliRun r = run_raylanes("render '" + data_dir + "nested_glass_12.json' --quiet --threads 2 -o " + mode +
                                   ".png --mode " + mode,
                               dir, "timeout 120");
        INFO(r.err);
        REQUIRE(r.exit_code == 0);
    }
    CHECK(file_bytes(dir / "scalar.png") == file_bytes(dir / "packet.png"));
    CHECK(file_bytes(dir / "scalar.png") == file_bytes(dir / "wavefront.png"));
}

TEST_CASE("render.samples is limited to 1..2^20 like --samples", "[work_bound][scene]") {
    CHECK(rt::load_scene_file(data_dir + "many_samples.json").render.samples == 1 << 20);
    try {
        (void)rt::load_scene_file(data_dir + "too_many_samples.json");
        FAIL("expected rt::Error");
    } catch (const rt::Error& e) {
        INFO(e.what());
        CHECK(e.exit_code() == 2);
        CHECK(std::string(e.what()).find("render.samples") != std::string::npos);
        CHECK(std::string(e.what()).find("1048576") != std::string::npos);
    }
}

TEST_CASE("progress updates during a one-tile render and never goes backwards", "[work_bound][cli]") {
    const fs::path dir = scratch_dir("work_bound_progress");
    // One pixel, 2^20 samples, one thread, the scalar reference: about 1.2 s here, several
    // updates at 250 ms (the 2-thread wavefront render took 0.5 s on a quiet machine: too few).
    const CliRun r = run_raylanes("render '" + data_dir + "many_samples.json' -o p.png --threads 1 --mode scalar --progress always", dir,
                           "timeout 300");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    // Each update redraws the bar after a carriage return: "[###   ]  12.3% ...".
    std::vector<double> percents;
    std::size_t at = 0;
    while ((at = r.err.find('%', at)) != std::string::npos) {
        std::size_t start = at;
        while (start > 0 && (std::isdigit(static_cast<unsigned char>(r.err[start - 1])) || r.err[start - 1] == '.'))
            --start;
        percents.push_back(std::stod(r.err.substr(start, at - start)));
        ++at;
    }
    INFO(percents.size() << " updates");
    CHECK(percents.size() >= 3);  // at least two while rendering, then 100
    CHECK(std::is_sorted(percents.begin(), percents.end()));
    REQUIRE_FALSE(percents.empty());
    CHECK(percents.back() == 100.0);
    const auto partial = std::count_if(percents.begin(), percents.end(), [](double p) { return p > 0 && p < 100; });
    CHECK(partial >= 2);
}

TEST_CASE("memory: the film of a 65536 x 4096 image under a 2 GiB address-space limit is refused up front",
          "[work_bound][cli]") {
#if defined(__SANITIZE_ADDRESS__)
    WARN("skipped under AddressSanitizer: its shadow memory does not fit under ulimit -v");
#else
    const fs::path dir = scratch_dir("work_bound_memory");
    const CliRun r = run_raylanes("render '" + data_dir + "huge_image.json' -o big.png", dir, "ulimit -v 2097152 &&");
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(one_error_line(r.err));
    CHECK(r.err.find("camera.width x camera.height = 65536 x 4096 needs 3.8 GiB") != std::string::npos);
    CHECK(r.err.find("ulimit -v") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "big.png"));
#endif
}

TEST_CASE("memory: the need is counted from the scene, the limit from the machine", "[work_bound]") {
    rt::Scene s = one_sphere(material(rt::MaterialType::dielectric), 5, 1.f / 1024.f);
    s.camera.width = 1000;
    s.camera.height = 10;
    const rt::WorkBound b = rt::work_bound(s);
    const rt::MemoryNeed w = rt::memory_need(s, b, rt::Mode::wavefront, 2);
    CHECK(w.image == 10000u * 15u);
    CHECK(w.bvh > 0);
    CHECK(w.queues == 2u * 6u * 3u * 512u * 52u);
    CHECK(rt::memory_need(s, b, rt::Mode::packet, 2).queues == 0);
    const rt::MemoryLimit limit = rt::memory_limit();
    CHECK(limit.bytes > w.image + w.bvh + w.queues);
    CHECK_FALSE(limit.what.empty());
    CHECK(rt::format_bytes(std::uint64_t(3) << 30) == "3.0 GiB");
    CHECK(rt::format_bytes(512) == "512 bytes");
}
