// raylanes explain: the ray tree against the render (all assignment scenes), known answers, JSON, usage errors.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "image/image.h"
#include "render/explain.h"
#include "render/renderer.h"
#include "render/scene_data.h"
#include "scene/load.h"
#include "simd/isa.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

using rt::test::CliRun;
using rt::test::run_raylanes;

std::string source(const std::string& relative) { return std::string(RT_SOURCE_DIR) + "/" + relative; }

/// What kinds of node a set of traces went through, to show the comparison covered them.
struct Seen {
    int miss = 0, dielectric = 0, mirror = 0, blocked = 0;
};

void count(const rt::Scene& scene, const rt::PixelTrace& trace, Seen& seen) {
    for (const rt::RayNode& n : trace.nodes) {
        if (!n.hit) {
            ++seen.miss;
            continue;
        }
        const rt::MaterialType type = scene.materials[std::size_t(n.material)].type;
        if (type == rt::MaterialType::dielectric) ++seen.dielectric;
        if (type == rt::MaterialType::mirror) ++seen.mirror;
        for (const rt::LightTerm& l : n.lights) seen.blocked += l.blocked ? 1 : 0;
    }
}

}  // namespace

TEST_CASE("explain's 8-bit value is the rendered pixel, for every pixel of every assignment scene", "[explain]") {
    Seen seen;
    int scenes = 0;
    for (const auto& entry : fs::directory_iterator(source("scenes/assignment"))) {
        if (entry.path().extension() != ".json") continue;
        ++scenes;
        rt::Scene scene = rt::load_scene_file(entry.path().string());
        scene.camera.width = 48;
        scene.camera.height = 36;  // every sample of the scene's own count: explain uses them all too
        const rt::SceneData data = rt::make_scene_data(scene, 2);
        rt::RenderOptions options;
        options.mode = rt::Mode::wavefront;  // the default mode; all modes write the same bytes
        options.isa = rt::simd::best_isa();
        options.threads = 2;
        options.prebuilt = &data;
        const rt::RenderResult render = rt::render(scene, options);
        const std::vector<std::uint8_t> bytes = rt::to_8bit(render.image, scene.render.tonemap);
        int mismatches = 0;
        for (int y = 0; y < 36; ++y) {
            for (int x = 0; x < 48; ++x) {
                const rt::PixelTrace trace = rt::explain_pixel(scene, data, x, y);
                count(scene, trace, seen);
                const std::size_t i = 3 * (std::size_t(y) * 48 + std::size_t(x));
                const bool same = trace.rgb8[0] == bytes[i] && trace.rgb8[1] == bytes[i + 1] &&
                                  trace.rgb8[2] == bytes[i + 2] && trace.deposits_match_film &&
                                  trace.roots.size() == std::size_t(scene.render.samples);
                if (!same && ++mismatches <= 3) {
                    FAIL_CHECK(entry.path().filename().string()
                               << " pixel (" << x << ", " << y << "): explain " << int(trace.rgb8[0]) << " "
                               << int(trace.rgb8[1]) << " " << int(trace.rgb8[2]) << ", render " << int(bytes[i])
                               << " " << int(bytes[i + 1]) << " " << int(bytes[i + 2])
                               << (trace.deposits_match_film ? "" : " (deposits do not add up to the film)"));
                }
            }
        }
        CHECK(mismatches == 0);
    }
    CHECK(scenes == 10);
    // The comparison went through misses, glass, mirrors and shadows. (No total internal
    // reflection: these scenes' glass is spheres, where every chord meets the surface at the
    // angle it entered at.)
    CHECK(seen.miss > 0);
    CHECK(seen.dielectric > 0);
    CHECK(seen.mirror > 0);
    CHECK(seen.blocked > 0);
}

TEST_CASE("explain: known answers for a sphere hit head-on and a miss", "[explain]") {
    const rt::Scene scene = rt::load_scene_file(source("tests/data/explain/one_sphere.json"));
    const rt::SceneData data = rt::make_scene_data(scene, 1);

    // Pixel (1, 1) of 3x3: image-plane point (1.5, 1.5), sx = (1.5 * 2/3 - 1) tan(15 deg) = 0 and
    // sy = 0, so the ray is the camera's forward (0, 0, -1) from the eye (0, 0, 5). It meets the
    // unit sphere at t = 5 - 1 = 4, point (0, 0, 1), outward normal (0, 0, 1), entering. The light
    // sits at the eye: l = (0, 0, 1), n.l = 1, h = normalize(l - d) = (0, 0, 1), n.h = 1, so
    // diffuse = kd I n.l = 0.5, specular = ks I 1^8 = 0.25, ambient = ka Ia = 0.2 * 0.1 = 0.02.
    // Pixel: 0.02 + 0.5 + 0.25 = 0.77; 8-bit round(255 * 0.77) = round(196.35) = 196.
    const rt::PixelTrace hit = rt::explain_pixel(scene, data, 1, 1);
    REQUIRE(hit.nodes.size() == 1);
    const rt::RayNode& n = hit.nodes[0];
    CHECK(n.kind == rt::RayKind::primary);
    CHECK(n.dir.x == 0.f);
    CHECK(n.dir.y == 0.f);
    CHECK(n.dir.z == -1.f);
    REQUIRE(n.hit);
    CHECK(n.t == 4.f);
    CHECK(n.on_sphere);
    CHECK(n.index == 0);
    CHECK(n.entering);
    CHECK(n.normal.x == 0.f);
    CHECK(n.normal.y == 0.f);
    CHECK(n.normal.z == 1.f);
    CHECK(n.point.z == 1.f);
    REQUIRE(n.lights.size() == 1);
    const rt::LightTerm& l = n.lights[0];
    CHECK(l.n_dot_l == 1.f);
    CHECK(l.n_dot_h == 1.f);
    CHECK(l.diffuse.x == 0.5f);
    CHECK(l.specular.x == 0.25f);
    CHECK(l.contribution.x == 0.75f);
    CHECK(l.shadow_tested);
    CHECK_FALSE(l.blocked);
    CHECK(l.distance == Approx(4.f).epsilon(1e-4));
    REQUIRE(n.deposits.size() == 2);
    CHECK(n.deposits[0].term == rt::Term::ambient);
    CHECK(n.deposits[0].color.x == 0.2f * 0.1f);
    CHECK(n.deposits[1].term == rt::Term::light);
    CHECK(hit.deposits_match_film);
    CHECK(hit.linear.x == Approx(0.77).epsilon(1e-6));
    CHECK(int(hit.rgb8[0]) == 196);
    CHECK(int(hit.rgb8[2]) == 196);

    // Pixel (0, 0): the ray leaves at about 14 degrees off axis, wider than the sphere's
    // asin(1/5) = 11.5 degrees: a miss, which adds the background (0.1, 0.2, 0.3), 8-bit
    // round(25.5, 51, 76.5) = (26, 51, 77).
    const rt::PixelTrace miss = rt::explain_pixel(scene, data, 0, 0);
    REQUIRE(miss.nodes.size() == 1);
    CHECK_FALSE(miss.nodes[0].hit);
    REQUIRE(miss.nodes[0].deposits.size() == 1);
    CHECK(miss.nodes[0].deposits[0].term == rt::Term::background);
    CHECK(int(miss.rgb8[0]) == 26);
    CHECK(int(miss.rgb8[1]) == 51);
    CHECK(int(miss.rgb8[2]) == 77);
}

TEST_CASE("explain: total internal reflection at a glass triangle seen from inside", "[explain]") {
    const rt::Scene scene = rt::load_scene_file(source("tests/data/explain/tir.json"));
    const rt::SceneData data = rt::make_scene_data(scene, 1);
    // The centre ray d = (0, 0, -1) meets the triangle at the origin; its geometric normal
    // (b-a) x (c-a) normalized is (0, sin 60, -cos 60) = (0, 0.866, -0.5), so d.n = 0.5 > 0: the
    // ray leaves the glass, eta = ior = 1.5, and 1 - eta^2 (1 - (d.n)^2) = 1 - 2.25 * 0.75 < 0:
    // total internal reflection, R = 1, no refracted ray. The reflected ray
    // d - 2 (d.n) n = (0, -0.866, -0.5) escapes: the pixel is the background (26, 51, 77).
    const rt::PixelTrace tr = rt::explain_pixel(scene, data, 1, 1);
    REQUIRE(tr.nodes.size() == 2);
    const rt::RayNode& n = tr.nodes[0];
    REQUIRE(n.hit);
    CHECK_FALSE(n.entering);
    REQUIRE(n.dielectric);
    CHECK(n.dielectric->eta == 1.5f);
    CHECK(n.dielectric->total_internal_reflection);
    CHECK(n.dielectric->r == 1.f);
    CHECK_FALSE(n.refract.exists);
    CHECK(n.reflect.traced);
    CHECK(tr.nodes[1].kind == rt::RayKind::reflect);
    CHECK(tr.nodes[1].dir.y == Approx(-0.8660254).epsilon(1e-5));
    CHECK_FALSE(tr.nodes[1].hit);
    CHECK(int(tr.rgb8[0]) == 26);
    CHECK(int(tr.rgb8[1]) == 51);
    CHECK(int(tr.rgb8[2]) == 77);
    // And the render agrees on every pixel of the little image.
    rt::RenderOptions options;
    options.mode = rt::Mode::scalar;
    options.prebuilt = &data;
    const std::vector<std::uint8_t> bytes = rt::to_8bit(rt::render(scene, options).image, scene.render.tonemap);
    for (int y = 0; y < 3; ++y) {
        for (int x = 0; x < 3; ++x) {
            const rt::PixelTrace p = rt::explain_pixel(scene, data, x, y);
            const std::size_t i = 3 * std::size_t(y * 3 + x);
            CHECK((p.rgb8[0] == bytes[i] && p.rgb8[1] == bytes[i + 1] && p.rgb8[2] == bytes[i + 2]));
        }
    }
}

TEST_CASE("explain: a glass pixel's tree, its split and Beer's factor, and one sample alone", "[explain]") {
    rt::Scene scene = rt::load_scene_file(source("scenes/assignment/08_schlick_beer.json"));
    scene.camera.width = 48;
    scene.camera.height = 36;
    const rt::SceneData data = rt::make_scene_data(scene, 2);
    // Pixel (30, 14) looks at the large ruby sphere (sphere 2).
    const rt::PixelTrace all = rt::explain_pixel(scene, data, 30, 14);
    const rt::RayNode& root = all.nodes[std::size_t(all.roots[0])];
    REQUIRE(root.hit);
    REQUIRE(root.dielectric);
    CHECK(root.entering);
    CHECK(root.dielectric->schlick);
    CHECK(root.dielectric->eta == 1.f / 1.5f);
    // Schlick: R0 = (0.5 / 2.5)^2 = 0.04, R = R0 + (1 - R0)(1 - cos)^5 >= 0.04.
    CHECK(root.dielectric->r >= 0.04f);
    REQUIRE(root.children.size() == 2);
    const rt::RayNode& inside = all.nodes[std::size_t(root.children[1])];
    CHECK(inside.kind == rt::RayKind::refract);
    CHECK(inside.medium.y == 1.1f);
    REQUIRE(inside.hit);
    CHECK_FALSE(inside.entering);
    CHECK(inside.beer.y == Approx(std::exp(-1.1 * double(inside.t))).epsilon(1e-5));
    CHECK(inside.weight_at_hit.y == inside.weight.y * inside.beer.y);

    // One sample alone: its own contribution, the sum of its nodes' deposits, not divided.
    const rt::PixelTrace one = rt::explain_pixel(scene, data, 30, 14, 2);
    REQUIRE(one.roots.size() == 1);
    CHECK(one.nodes[0].sample == 2);
    std::int64_t red = 0;
    for (const rt::RayNode& n : one.nodes) red += n.adds[0];
    CHECK(red == one.sum[0]);
    CHECK(one.linear.x == float(double(red) / 4294967296.0));
}

TEST_CASE("explain CLI: text and JSON carry the same numbers, and the rendered pixel", "[explain][cli]") {
    const std::string args = "explain scenes/assignment/08_schlick_beer.json --pixel 30,14 --width 48 --height 36";
    const CliRun text = run_raylanes(args, RT_SOURCE_DIR);
    INFO(text.err);
    REQUIRE(text.exit_code == 0);
    const CliRun json = run_raylanes(args + " --json", RT_SOURCE_DIR);
    REQUIRE(json.exit_code == 0);
    const nlohmann::json j = nlohmann::json::parse(json.out);
    CHECK(j["pixel"] == nlohmann::json::array({30, 14}));
    CHECK(j["samples"] == 4);
    REQUIRE(j["trees"].size() == 4);

    // The final line: "8-bit (r, g, b)" in the text, "rgb8" in the JSON.
    std::smatch m;
    REQUIRE(std::regex_search(text.out, m, std::regex(R"(8-bit \((\d+), (\d+), (\d+)\))")));
    CHECK(j["rgb8"] == nlohmann::json::array({std::stoi(m[1]), std::stoi(m[2]), std::stoi(m[3])}));
    // The first hit distance, as printed (%.6g) and as stored.
    REQUIRE(std::regex_search(text.out, m, std::regex(R"(hit t ([0-9.e+-]+))")));
    char t[32];
    std::snprintf(t, sizeof t, "%.6g", j["trees"][0]["ray"]["hit"]["t"].get<double>());
    CHECK(m[1].str() == t);
    CHECK(j["trees"][0]["ray"]["hit"]["primitive"]["kind"] == "sphere");
    CHECK(j["trees"][0]["ray"]["hit"]["dielectric"]["fresnel"] == "schlick");
    CHECK(text.out.find("Schlick R") != std::string::npos);
    CHECK(text.out.find("Beer's factor") != std::string::npos);

    // The rendered pixel, through the CLI too.
    const fs::path ppm = rt::test::scratch_dir("explain_json") / "render.ppm";
    const CliRun r = run_raylanes("render scenes/assignment/08_schlick_beer.json --width 48 --height 36 --quiet -o '" +
                               ppm.string() + "'", RT_SOURCE_DIR);
    REQUIRE(r.exit_code == 0);
    std::ifstream f(ppm, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(f)), {});
    const std::size_t header = std::string("P6\n48 36\n255\n").size();
    const std::size_t i = header + 3 * (14 * 48 + 30);
    CHECK(j["rgb8"] == nlohmann::json::array({int(std::uint8_t(bytes[i])), int(std::uint8_t(bytes[i + 1])),
                                              int(std::uint8_t(bytes[i + 2]))}));

    // --sample K: that sample alone, with a note.
    const CliRun one = run_raylanes(args + " --sample 1", RT_SOURCE_DIR);
    REQUIRE(one.exit_code == 0);
    CHECK(one.out.find("sample 1 alone") != std::string::npos);
    CHECK(one.out.find("note: the rendered pixel is the average of all 4 samples") != std::string::npos);
    const CliRun one_json = run_raylanes(args + " --sample 1 --json", RT_SOURCE_DIR);
    REQUIRE(one_json.exit_code == 0);
    CHECK(nlohmann::json::parse(one_json.out)["only_sample"] == 1);

    // A shadowed floor pixel names its blocker.
    const CliRun shadow = run_raylanes("explain scenes/assignment/05_shadows.json --pixel 28,20 --width 48 --height 36 --json", RT_SOURCE_DIR);
    REQUIRE(shadow.exit_code == 0);
    CHECK(shadow.out.find("\"blocked_by\"") != std::string::npos);
}

TEST_CASE("explain CLI: help and usage errors", "[explain][cli]") {
    const CliRun help = run_raylanes("explain --help", RT_SOURCE_DIR);
    CHECK(help.exit_code == 0);
    CHECK(help.out.rfind("usage: raylanes explain SCENE.json --pixel X,Y", 0) == 0);
    CHECK(run_raylanes("--help", RT_SOURCE_DIR).out.find("raylanes explain") != std::string::npos);

    const std::string scene = "tests/data/explain/one_sphere.json";
    const std::pair<std::string, std::string> cases[] = {
        {scene + " --pixel 3,0", "raylanes: error: --pixel 3,0: outside the 3x3 image\n"},
        {scene + " --pixel 0,7", "raylanes: error: --pixel 0,7: outside the 3x3 image\n"},
        {scene + " --pixel 1", "raylanes: error: --pixel: expected X,Y (two integers, 0,0 top-left), got '1'\n"},
        {scene + " --pixel a,1", "raylanes: error: --pixel: expected an integer in 0..65535, got 'a'\n"},
        {scene + " --pixel 1,2,3", "raylanes: error: --pixel: expected an integer in 0..65535, got '2,3'\n"},
        {scene + " --pixel -1,0", "raylanes: error: --pixel: expected an integer in 0..65535, got '-1'\n"},
        {scene + " --pixel", "raylanes: error: --pixel: missing value\n"},
        {scene, "raylanes: error: explain: missing --pixel X,Y (see raylanes explain --help)\n"},
        {"--pixel 1,1", "raylanes: error: explain: missing SCENE.json (see raylanes explain --help)\n"},
        {scene + " --pixel 1,1 --sample 1", "raylanes: error: --sample 1: the scene has 1 samples per pixel (0..0)\n"},
        {scene + " --pixel 1,1 --mode packet",
         "raylanes: error: explain: unknown option '--mode' (see raylanes explain --help)\n"},
        {scene + " --pixel 5,5 --width 4", "raylanes: error: --pixel 5,5: outside the 4x3 image\n"},
        // The same overrides and checks as render (app/overrides.h).
        {scene + " --pixel 1,1 --sampler jittered --samples 3",
         "raylanes: error: --sampler jittered: the jittered sampler needs a perfect square (n x n strata) of samples, got 3\n"},
        {scene + " --pixel 1,1 --sampler stratified",
         "raylanes: error: --sampler: expected center, jittered or random, got 'stratified'\n"},
        {scene + " --pixel 1,1 --max-rays-per-sample 0",
         "raylanes: error: --max-rays-per-sample: expected an integer in 1..9007199254740992, got '0'\n"},
    };
    for (const auto& [args, message] : cases) {
        const CliRun r = run_raylanes("explain " + args, RT_SOURCE_DIR);
        INFO("explain " << args);
        CHECK(r.exit_code == 2);
        CHECK(r.err == message);
        CHECK(r.out.empty());
    }
    // The overrides apply: a larger image has the pixel.
    CHECK(run_raylanes("explain " + scene + " --pixel 5,5 --width 8 --height 8", RT_SOURCE_DIR).exit_code == 0);
    const CliRun jittered = run_raylanes("explain " + scene + " --pixel 1,1 --sampler jittered --samples 4", RT_SOURCE_DIR);
    CHECK(jittered.exit_code == 0);
    CHECK(jittered.out.find("average of 4 samples") != std::string::npos);
}
