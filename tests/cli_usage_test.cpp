// The CLI's own usage: per-command help, "did you mean" for options and commands, the scene-first
// shorthand, --sampler and --threads 0 (README.md, "The CLI").
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

using rt::test::CliRun;
using rt::test::run_raylanes;
using rt::test::scratch_dir;

const char* small_scene = R"({
  "camera": { "eye": [0, 0, 3], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 40, "width": 12, "height": 8 },
  "render": { "samples": 4, "sampler": "jittered", "max_depth": 2, "background": [0.1, 0.2, 0.3],
              "ambient": [0.1, 0.1, 0.1], "shading": "blinn-phong" },
  "materials": { "m": { "type": "phong", "ka": [0.2, 0.2, 0.2], "kd": [0.7, 0.3, 0.2], "ks": [0.3, 0.3, 0.3], "shininess": 16 } },
  "lights": [ { "type": "point", "position": [2, 3, 3], "intensity": [1, 1, 1] } ],
  "objects": [ { "type": "sphere", "center": [0, 0, 0], "radius": 0.9, "material": "m" } ]
})";

}  // namespace

TEST_CASE("each command prints its own usage with --help and exits 0", "[cli][usage]") {
    const fs::path dir = scratch_dir("usage_help");
    for (const std::string command : {"render", "info", "diff"}) {
        const CliRun r = run_raylanes(command + " --help", dir);
        INFO(command);
        CHECK(r.exit_code == 0);
        CHECK(r.err.empty());
        CHECK(r.out.rfind("usage: raylanes " + command, 0) == 0);
        CHECK(r.out.find("Exit codes: 0 done") != std::string::npos);
    }
    // render's help says where the image goes when -o is not given.
    const CliRun render = run_raylanes("render -h", dir);
    CHECK(render.out.find("Default: the scene file's name with .png, in the current") != std::string::npos);
    CHECK(render.out.find("--sampler S") != std::string::npos);
    const CliRun overview = run_raylanes("--help", dir);
    CHECK(overview.exit_code == 0);
    CHECK(overview.out.find("raylanes COMMAND --help") != std::string::npos);
    CHECK(run_raylanes("help diff", dir).out.rfind("usage: raylanes diff", 0) == 0);
}

TEST_CASE("unknown options and commands get the nearest valid name", "[cli][usage]") {
    const fs::path dir = scratch_dir("usage_typos");
    std::ofstream(dir / "s.json") << small_scene;
    const auto check = [&](const std::string& args, const std::string& message) {
        const CliRun r = run_raylanes(args, dir);
        INFO(args);
        CHECK(r.exit_code == 2);
        CHECK(r.err == "raylanes: error: " + message + "\n");
        CHECK_FALSE(fs::exists(dir / "s.png"));
    };
    check("render s.json --spp 4", "render: unknown option '--spp'; did you mean '--samples'? (see raylanes render --help)");
    check("render s.json --sampels=4",
          "render: unknown option '--sampels'; did you mean '--samples'? (see raylanes render --help)");
    check("render s.json -threads 2",
          "render: unknown option '-threads'; did you mean '--threads'? (see raylanes render --help)");
    check("render s.json --frobnicate", "render: unknown option '--frobnicate' (see raylanes render --help)");
    check("info s.json --stats -", "info: unknown option '--stats' (see raylanes info --help)");
    check("diff a.png b.png --max-dif 3",
          "diff: unknown option '--max-dif'; did you mean '--max-diff'? (see raylanes diff --help)");
    check("rendr s.json", "unknown command 'rendr'; did you mean 'render'? (see raylanes --help)");
    check("frobnicate", "unknown command 'frobnicate' (see raylanes --help)");
}

TEST_CASE("raylanes SCENE.json renders like raylanes render SCENE.json", "[cli][usage]") {
    const fs::path dir = scratch_dir("usage_shorthand");
    std::ofstream(dir / "s.json") << small_scene;
    REQUIRE(run_raylanes("render s.json -o long.ppm --quiet", dir).exit_code == 0);
    REQUIRE(run_raylanes("s.json -o short.ppm --quiet", dir).exit_code == 0);
    const CliRun plain = run_raylanes("s.json --quiet", dir);
    CHECK(plain.exit_code == 0);
    CHECK(fs::exists(dir / "s.png"));
    std::ifstream a(dir / "long.ppm", std::ios::binary), b(dir / "short.ppm", std::ios::binary);
    CHECK(std::string(std::istreambuf_iterator<char>(a), {}) == std::string(std::istreambuf_iterator<char>(b), {}));
    const CliRun missing = run_raylanes("nothere.json", dir);
    CHECK(missing.exit_code == 2);
    CHECK(missing.err == "raylanes: error: nothere.json: cannot read scene file: No such file or directory\n");
}

TEST_CASE("the --sampler flag overrides the scene's sampler, and --threads 0 means all cores", "[cli][usage]") {
    const fs::path dir = scratch_dir("usage_sampler");
    std::ofstream(dir / "s.json") << small_scene;
    REQUIRE(run_raylanes("render s.json -o jittered.ppm --quiet", dir).exit_code == 0);
    REQUIRE(run_raylanes("render s.json --sampler center -o center.ppm --quiet", dir).exit_code == 0);
    REQUIRE(run_raylanes("render s.json --sampler center --samples 1 -o center1.ppm --quiet --threads 0", dir).exit_code == 0);
    const auto bytes = [&](const char* name) {
        std::ifstream f(dir / name, std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(f), {});
    };
    // The center sampler puts every sample at the pixel centre: 4 samples give the 1-sample image.
    CHECK(bytes("center.ppm") == bytes("center1.ppm"));
    CHECK(bytes("center.ppm") != bytes("jittered.ppm"));
    const CliRun bad = run_raylanes("render s.json --sampler stratified", dir);
    CHECK(bad.exit_code == 2);
    CHECK(bad.err == "raylanes: error: --sampler: expected center, jittered or random, got 'stratified'\n");
    const CliRun square = run_raylanes("render s.json --sampler jittered --samples 3", dir);
    CHECK(square.exit_code == 2);
    CHECK(square.err.find("perfect square") != std::string::npos);
    const CliRun stats = run_raylanes("render s.json --threads 0 --quiet --stats -", dir);
    CHECK(stats.exit_code == 0);
    CHECK(stats.out.find("\"threads\": 0") == std::string::npos);
}

TEST_CASE("the --crop flag renders a window with the same pixels as the full render", "[cli][usage][crop]") {
    const fs::path dir = scratch_dir("usage_crop");
    std::ofstream(dir / "s.json") << small_scene;
    // 40x30 in tiles of 16: the window 5..27 x 3..20 cuts tiles on every side.
    REQUIRE(run_raylanes("render s.json --width 40 --height 30 -o full.ppm --quiet", dir).exit_code == 0);
    for (const std::string mode : {"scalar", "packet", "wavefront"}) {
        const CliRun r = run_raylanes("render s.json --width 40 --height 30 --crop 5,3,27,20 --mode " + mode +
                                   " -o crop.ppm --aov depth --quiet --stats s.stats.json",
                               dir);
        INFO(mode << ": " << r.err);
        REQUIRE(r.exit_code == 0);
        const auto read_ppm = [&](const char* name, int& w, int& h) {
            std::ifstream f(dir / name, std::ios::binary);
            std::string magic;
            int max = 0;
            f >> magic >> w >> h >> max;
            f.get();
            return std::string(std::istreambuf_iterator<char>(f), {});
        };
        int fw = 0, fh = 0, cw = 0, ch = 0;
        const std::string full = read_ppm("full.ppm", fw, fh), crop = read_ppm("crop.ppm", cw, ch);
        REQUIRE(cw == 22);
        REQUIRE(ch == 17);
        for (int y = 0; y < ch; ++y)
            CHECK(crop.substr(std::size_t(y * cw * 3), std::size_t(cw * 3)) ==
                  full.substr(std::size_t(((y + 3) * fw + 5) * 3), std::size_t(cw * 3)));
        // The AOVs are cut to the same window; the stats say which window was written.
        std::ifstream pfm(dir / "crop.aov-depth.pfm", std::ios::binary);
        std::string magic;
        int w = 0, h = 0;
        pfm >> magic >> w >> h;
        CHECK(w == 22);
        CHECK(h == 17);
        std::ifstream stats(dir / "s.stats.json");
        const std::string text(std::istreambuf_iterator<char>(stats), {});
        CHECK(text.find("\"crop\": [\n    5,\n    3,\n    27,\n    20\n  ]") != std::string::npos);
    }
    const CliRun outside = run_raylanes("render s.json --crop 0,0,13,4", dir);
    CHECK(outside.exit_code == 2);
    CHECK(outside.err == "raylanes: error: --crop: 0,0,13,4 is not a window of the 12x8 image "
                         "(0 <= X0 < X1 <= width, 0 <= Y0 < Y1 <= height)\n");
    const CliRun empty = run_raylanes("render s.json --crop 3,3,3,5", dir);
    CHECK(empty.exit_code == 2);
    const CliRun malformed = run_raylanes("render s.json --crop 1,2,3", dir);
    CHECK(malformed.exit_code == 2);
    CHECK(malformed.err == "raylanes: error: --crop: expected X0,Y0,X1,Y1 (four integers), got '1,2,3'\n");
    CHECK_FALSE(fs::exists(dir / "s.png"));
}
