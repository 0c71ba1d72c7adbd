// The raylanes CLI end to end: outputs in each format, --stats, diff, and bad input (exit 2, one line, no file).
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

using rt::test::CliRun;
using rt::test::file_bytes;
using rt::test::run_raylanes;
using rt::test::scratch_dir;
using rt::test::write_file;

const char* tiny_scene = R"({
  // a sphere over a triangle floor, lit, with a mirror
  "camera": { "eye": [0, 1, 4], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 45, "width": 24, "height": 16 },
  "render": { "samples": 4, "sampler": "jittered", "max_depth": 3, "background": [0.2, 0.3, 0.4],
              "ambient": [0.1, 0.1, 0.1], "shading": "blinn-phong" },
  "materials": { "red": { "type": "phong", "ka": [0.5, 0, 0], "kd": [0.8, 0.1, 0.1], "ks": [0.5, 0.5, 0.5], "shininess": 32 },
                 "chrome": { "type": "mirror", "km": [0.8, 0.8, 0.8] } },
  "lights": [ { "type": "point", "position": [3, 4, 3], "intensity": [1, 1, 1] } ],
  "objects": [ { "type": "sphere", "center": [0, 0, 0], "radius": 0.8, "material": "chrome" },
               { "type": "triangle", "vertices": [[-3, -0.8, -3], [-3, -0.8, 3], [3, -0.8, 3]], "material": "red" } ]
})";

}  // namespace

TEST_CASE("render writes PNG, PPM and HDR, chosen by extension", "[cli]") {
    const fs::path dir = scratch_dir("cli_formats");
    write_file(dir / "tiny.json", tiny_scene);
    for (const char* ext : {"png", "ppm", "hdr"}) {
        const CliRun r = run_raylanes(std::string("render tiny.json -o out.") + ext + " --quiet", dir);
        INFO(r.err);
        CHECK(r.exit_code == 0);
        CHECK(fs::file_size(dir / (std::string("out.") + ext)) > 0);
    }
    CHECK(file_bytes(dir / "out.ppm").rfind("P6\n24 16\n255\n", 0) == 0);
    CHECK(file_bytes(dir / "out.hdr").rfind("#?RADIANCE", 0) == 0);
    // Without -o the image is named after the scene, in the current folder.
    CHECK(run_raylanes("render tiny.json --quiet", dir).exit_code == 0);
    CHECK(fs::exists(dir / "tiny.png"));
    // The PNG and the PPM hold the same pixels.
    const CliRun d = run_raylanes("diff out.png out.ppm", dir);
    CHECK(d.exit_code == 0);
    CHECK(d.out.find("differing pixels: 0 of 384") != std::string::npos);
}

TEST_CASE("stats JSON parses and adds up, in every mode", "[cli]") {
    const fs::path dir = scratch_dir("cli_stats");
    write_file(dir / "tiny.json", tiny_scene);
    for (const char* mode : {"scalar", "packet", "wavefront"}) {
        const CliRun r = run_raylanes(std::string("render tiny.json -o a.png --quiet --threads 2 --stats - --mode ") + mode, dir);
        REQUIRE(r.exit_code == 0);
        const nlohmann::json s = nlohmann::json::parse(r.out);
        CHECK(s["mode"] == mode);
        CHECK(s["width"] == 24);
        CHECK(s["height"] == 16);
        CHECK(s["samples"] == 4);
        CHECK(s["threads"] == 2);
        const auto& rays = s["rays"];
        CHECK(rays["primary"].get<long>() == 24 * 16 * 4);
        CHECK(rays["total"].get<long>() ==
              rays["primary"].get<long>() + rays["shadow"].get<long>() + rays["secondary"].get<long>());
        long bounce_rays = 0, bounce_shadow = 0;
        for (const auto& b : s["bounces"]) {
            bounce_rays += b["rays"].get<long>();
            bounce_shadow += b["shadow_rays"].get<long>();
            CHECK(b["lane_utilization"].get<double>() > 0.0);
            CHECK(b["lane_utilization"].get<double>() <= 1.0);
        }
        CHECK(bounce_rays == rays["primary"].get<long>() + rays["secondary"].get<long>());
        CHECK(bounce_shadow == rays["shadow"].get<long>());
        CHECK(s["bounces"][0]["depth"] == 0);
        const double render_s = s["time_s"]["render"].get<double>();
        CHECK(s["mrays_per_s"].get<double>() == Approx(double(rays["total"].get<long>()) / render_s / 1e6));
        if (std::string(mode) == "scalar") CHECK(s["lanes"] == 1);
    }
    // To a file: the same document.
    CHECK(run_raylanes("render tiny.json -o a.png --quiet --stats s.json", dir).exit_code == 0);
    CHECK(nlohmann::json::parse(file_bytes(dir / "s.json"))["rays"]["primary"] == 24 * 16 * 4);
}

TEST_CASE("diff: an image against itself is zero, a different one exits 1 over --max-diff", "[cli]") {
    const fs::path dir = scratch_dir("cli_diff");
    write_file(dir / "tiny.json", tiny_scene);
    REQUIRE(run_raylanes("render tiny.json -o a.png --quiet", dir).exit_code == 0);
    REQUIRE(run_raylanes("render tiny.json -o b.png --quiet --seed 5", dir).exit_code == 0);
    const CliRun same = run_raylanes("diff a.png a.png", dir);
    CHECK(same.exit_code == 0);
    CHECK(same.out.find("differing pixels: 0") != std::string::npos);
    CHECK(same.out.find("PSNR: inf") != std::string::npos);
    const CliRun other = run_raylanes("diff a.png b.png", dir);
    CHECK(other.exit_code == 1);
    CHECK(run_raylanes("diff a.png b.png --max-diff 255", dir).exit_code == 0);
}

TEST_CASE("bare raylanes renders the built-in default scene to raylanes.png", "[cli]") {
    const fs::path dir = scratch_dir("cli_default");
    const CliRun r = run_raylanes("", dir);
    INFO(r.err);
    CHECK(r.exit_code == 0);
    CHECK(fs::file_size(dir / "raylanes.png") > 1000);
}

namespace {

/// Renders `scene_text` expecting a one-line error with exit code `code` that contains every
/// string of `expect`, and checks that no output appeared and an existing one is untouched.
void expect_error(const std::string& scene_text, const std::string& extra_args, int code,
                  std::vector<std::string> expect) {
    const fs::path dir = scratch_dir("cli_bad");
    write_file(dir / "s.json", scene_text);
    write_file(dir / "keep.png", "old bytes");
    const CliRun r = run_raylanes("render s.json -o keep.png --quiet " + extra_args, dir);
    INFO("stderr: " << r.err);
    CHECK(r.exit_code == code);
    CHECK(r.err.rfind("raylanes: error: ", 0) == 0);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    for (const std::string& e : expect) CHECK(r.err.find(e) != std::string::npos);
    CHECK(file_bytes(dir / "keep.png") == "old bytes");
    // No temporary file or other output is left behind (the runner captures stdout and stderr
    // outside the folder).
    int files = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
        const std::string name = e.path().filename().string();
        if (name != "s.json" && name != "keep.png") {
            FAIL_CHECK("unexpected file " << name);
        }
        ++files;
    }
    CHECK(files == 2);
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
    const std::size_t at = s.find(from);
    REQUIRE(at != std::string::npos);
    return s.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("bad scenes and bad flags: exit 2, one line naming the place, no output", "[cli][bad-input]") {
    const std::string good = tiny_scene;
    SECTION("malformed JSON names line and column") { expect_error(replace(good, "\"fov_y\": 45,", "\"fov_y\": 45"), "", 2, {"s.json:3:"}); }
    SECTION("unknown key with a suggestion") { expect_error(replace(good, "\"samples\"", "\"sampels\""), "", 2, {"s.json:4:", "render.sampels", "samples"}); }
    SECTION("missing key") { expect_error(replace(good, "\"fov_y\": 45, ", ""), "", 2, {"s.json:", "fov_y"}); }
    SECTION("wrong type") { expect_error(replace(good, "\"fov_y\": 45", "\"fov_y\": \"wide\""), "", 2, {"camera.fov_y"}); }
    SECTION("negative radius") { expect_error(replace(good, "\"radius\": 0.8", "\"radius\": -1"), "", 2, {"objects[0].radius", "-1"}); }
    SECTION("undefined material") { expect_error(replace(good, "\"material\": \"chrome\"", "\"material\": \"crome\""), "", 2, {"objects[0].material", "crome"}); }
    SECTION("jittered needs a perfect square") { expect_error(good, "--samples 3", 2, {"--samples", "perfect square"}); }
    SECTION("bad width flag") { expect_error(good, "--width 0", 2, {"--width"}); }
    SECTION("unknown flag") { expect_error(good, "--fast", 2, {"--fast"}); }
    SECTION("unknown mode") { expect_error(good, "--mode simd", 2, {"--mode", "simd"}); }
    SECTION("unknown isa") { expect_error(good, "--isa neon", 2, {"--isa", "neon"}); }
    SECTION("film too large for memory") { expect_error(good, "--width 65536 --height 65536", 2, {"2^28"}); }
    SECTION("up parallel to the view") { expect_error(replace(good, "\"up\": [0, 1, 0]", "\"up\": [0, -1, -4]"), "", 2, {"camera.up"}); }
    SECTION("degenerate triangle") { expect_error(replace(good, "[3, -0.8, 3]", "[-3, -0.8, 0]"), "", 2, {"objects[1]"}); }
}

TEST_CASE("unreadable scene and unwritable output fail cleanly", "[cli][bad-input]") {
    const fs::path dir = scratch_dir("cli_io");
    write_file(dir / "tiny.json", tiny_scene);
    const CliRun missing = run_raylanes("render nowhere.json --quiet", dir);
    CHECK(missing.exit_code == 2);
    CHECK(missing.err.find("nowhere.json") != std::string::npos);
    write_file(dir / "file", "x");
    const CliRun unwritable = run_raylanes("render tiny.json -o file/out.png --quiet", dir);
    CHECK(unwritable.exit_code != 0);
    CHECK(unwritable.err.find("file/out.png") != std::string::npos);
    const CliRun bad_ext = run_raylanes("render tiny.json -o out.jpg --quiet", dir);
    CHECK(bad_ext.exit_code == 2);
    CHECK_FALSE(fs::exists(dir / "out.jpg"));
}
