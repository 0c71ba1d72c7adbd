// AOVs: known values on a one-sphere scene, determinism across modes, ISAs and threads, file names
// and formats (PFM parsed back, PNG with its legend), and the --aov flag end to end.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "image/false_colour.h"
#include "image/image.h"
#include "image/pfm.h"
#include "render/aov.h"
#include "render/renderer.h"
#include "scene/load.h"
#include "test_util.h"

namespace fs = std::filesystem;
using rt::AovKind;
using rt::Mode;

namespace {

using rt::test::CliRun;
using rt::test::file_bytes;
using rt::test::run_raylanes;
using rt::test::scratch_dir;

const std::vector<AovKind> all_aovs = {AovKind::lanes, AovKind::nodes, AovKind::tests, AovKind::depth, AovKind::rays};

std::string data_file(const std::string& name) { return std::string(RT_SOURCE_DIR) + "/tests/data/aov/" + name; }

rt::RenderOptions options(Mode mode, rt::simd::Isa isa, int threads) {
    rt::RenderOptions o;
    o.mode = mode;
    o.isa = isa;
    o.threads = threads;
    return o;
}

const rt::GreyImage& find(const std::vector<rt::AovImage>& aovs, AovKind kind) {
    for (const rt::AovImage& a : aovs)
        if (a.kind == kind) return a.values;
    FAIL("AOV " << rt::aov_name(kind) << " missing");
    throw std::logic_error("unreachable");
}

/// Index of the first value whose bits differ, or -1.
long first_difference(const rt::GreyImage& a, const rt::GreyImage& b) {
    if (a.values.size() != b.values.size()) return 0;
    for (std::size_t i = 0; i < a.values.size(); ++i)
        if (std::memcmp(&a.values[i], &b.values[i], sizeof(float)) != 0) return long(i);
    return -1;
}

}  // namespace

TEST_CASE("AOV names parse, and files are named after the image", "[aov]") {
    CHECK(rt::parse_aov_list("nodes") == std::vector<AovKind>{AovKind::nodes});
    CHECK(rt::parse_aov_list("rays,lanes,depth,tests,nodes") ==
          std::vector<AovKind>{AovKind::rays, AovKind::lanes, AovKind::depth, AovKind::tests, AovKind::nodes});
    for (const char* bad : {"", "node", "nodes,", "nodes,nodes", "Nodes", "nodes lanes"}) {
        INFO("'" << bad << "'");
        CHECK_THROWS_AS(rt::parse_aov_list(bad), rt::Error);
    }
    CHECK(rt::aov_path("out.png", AovKind::nodes, ".png") == "out.aov-nodes.png");
    CHECK(rt::aov_path("out.png", AovKind::nodes, ".pfm") == "out.aov-nodes.pfm");
    CHECK(rt::aov_path("renders/a.b.hdr", AovKind::lanes, ".pfm") == "renders/a.b.aov-lanes.pfm");
}

TEST_CASE("PFM: little-endian greyscale, rows bottom to top, parsed back", "[aov][pfm]") {
    const rt::GreyImage image{3, 2, {1.f, 2.f, 3.f, 4.5f, -0.25f, 1e30f}};
    const std::vector<std::uint8_t> bytes = rt::encode_pfm(image);
    const std::string header = "Pf\n3 2\n-1.0\n";
    REQUIRE(bytes.size() == header.size() + 6 * 4);
    CHECK(std::string(bytes.begin(), bytes.begin() + std::ptrdiff_t(header.size())) == header);
    // The first stored row is the image's bottom row: 4.5 = 0x40900000, little-endian.
    const std::uint8_t first[4] = {0x00, 0x00, 0x90, 0x40};
    CHECK(std::memcmp(bytes.data() + header.size(), first, 4) == 0);
    const rt::GreyImage back = rt::decode_pfm(std::string(bytes.begin(), bytes.end()), "x.pfm");
    CHECK(back.width == 3);
    CHECK(back.height == 2);
    CHECK(first_difference(back, image) == -1);
    // Big-endian (positive scale) reads too; malformed files are errors.
    std::string big = "Pf\n1 1\n1.0\n";
    big += std::string("\x40\x90\x00\x00", 4);
    CHECK(rt::decode_pfm(big, "b.pfm").values == std::vector<float>{4.5f});
    for (const char* bad : {"", "PF\n1 1\n-1.0\n0000", "Pf\n1 1\n-1.0\n000", "Pf\n0 1\n-1.0\n", "Pf\n1 1\n0\n0000"}) {
        INFO("'" << bad << "'");
        CHECK_THROWS_AS(rt::decode_pfm(bad, "bad.pfm"), rt::Error);
    }
}

TEST_CASE("AOVs of one lit sphere: values worked out by hand", "[aov]") {
    const rt::Scene scene = rt::load_scene_file(data_file("one_sphere.json"));
    const auto aovs = rt::render_aovs(scene, options(Mode::scalar, rt::simd::Isa::scalar, 1), all_aovs);
    const rt::GreyImage &rays = find(aovs, AovKind::rays), &depth = find(aovs, AovKind::depth),
                        &tests = find(aovs, AovKind::tests), &nodes = find(aovs, AovKind::nodes),
                        &lanes = find(aovs, AovKind::lanes);
    const int w = scene.camera.width, h = scene.camera.height;
    REQUIRE(rays.values.size() == std::size_t(w * h));
    int hits = 0;
    for (int i = 0; i < w * h; ++i) {
        INFO("pixel " << i % w << "," << i / w);
        // Phong, no km: no secondary ray, so the deepest bounce is 0 everywhere.
        CHECK(depth.values[i] == 0.f);
        CHECK(lanes.values[i] == 1.f);  // scalar: every lane (the only one) is live
        // A miss traces its primary ray only; a hit adds one shadow ray per light (both lights
        // face every visible point).
        const bool hit = rays.values[i] != 1.f;
        if (hit) {
            ++hits;
            CHECK(rays.values[i] == 3.f);
            // One primitive: each of the three rays reaches the leaf and tests the sphere once;
            // the tree is a root over that leaf, so each ray visits one node.
            CHECK(tests.values[i] == 3.f);
            CHECK(nodes.values[i] == 3.f);
        } else {
            CHECK(tests.values[i] <= 1.f);  // inside the sphere's box or not
            CHECK(nodes.values[i] == 1.f);
        }
    }
    // The sphere (radius 1 at distance 5, fov 30) covers the middle of the picture, not its corners.
    CHECK(rays.values[std::size_t((h / 2) * w + w / 2)] == 3.f);
    CHECK(rays.values[0] == 1.f);
    CHECK(hits > 4);
    CHECK(hits < w * h - 4);
    // The rays AOV adds up to the renderer's own count.
    const rt::RenderResult r = rt::render(scene, options(Mode::scalar, rt::simd::Isa::scalar, 1));
    std::uint64_t counted = 0;
    for (const rt::BounceStats& b : r.counters.bounces) counted += b.rays + b.shadow_rays;
    double sum = 0;
    for (float v : rays.values) sum += v;
    CHECK(sum == double(counted));
}

TEST_CASE("AOVs of a mirror sphere: one bounce, no shadow rays", "[aov]") {
    rt::Scene scene = rt::load_scene_file(data_file("one_sphere.json"));
    rt::Material chrome;
    chrome.name = "chrome";
    chrome.type = rt::MaterialType::mirror;
    chrome.km = {0.9f, 0.9f, 0.9f};
    scene.materials[0] = chrome;
    const auto aovs = rt::render_aovs(scene, options(Mode::scalar, rt::simd::Isa::scalar, 1), all_aovs);
    const rt::GreyImage &rays = find(aovs, AovKind::rays), &depth = find(aovs, AovKind::depth);
    int hits = 0;
    for (std::size_t i = 0; i < rays.values.size(); ++i) {
        INFO("pixel " << i);
        // A hit reflects once, outward from a convex sphere, to the background: depth 1, 2 rays.
        if (rays.values[i] == 1.f) {
            CHECK(depth.values[i] == 0.f);
        } else {
            ++hits;
            CHECK(rays.values[i] == 2.f);
            CHECK(depth.values[i] == 1.f);
        }
    }
    CHECK(hits > 4);
}

TEST_CASE("AOVs are the same in every mode, ISA and thread count, lanes per mode", "[aov]") {
    const rt::Scene scene = rt::load_scene_file(data_file("divergent.json"));
    const auto reference = rt::render_aovs(scene, options(Mode::scalar, rt::simd::Isa::scalar, 1), all_aovs);
    const rt::GreyImage& depth = find(reference, AovKind::depth);
    CHECK(*std::max_element(depth.values.begin(), depth.values.end()) >= 2.f);  // the trees do diverge
    for (rt::simd::Isa isa : rt::test::runnable_simd_isas()) {
        for (Mode mode : {Mode::packet, Mode::wavefront}) {
            const auto one = rt::render_aovs(scene, options(mode, isa, 1), all_aovs);
            const auto three = rt::render_aovs(scene, options(mode, isa, 3), all_aovs);
            for (AovKind kind : all_aovs) {
                INFO(rt::mode_name(mode) << " " << rt::simd::isa_name(isa) << " " << rt::aov_name(kind));
                // Lane use belongs to the mode and ISA, but not to the thread count.
                CHECK(first_difference(find(one, kind), find(three, kind)) == -1);
                if (kind != AovKind::lanes) CHECK(first_difference(find(one, kind), find(reference, kind)) == -1);
            }
            const rt::GreyImage& lanes = find(one, AovKind::lanes);
            const float lo = *std::min_element(lanes.values.begin(), lanes.values.end());
            const float hi = *std::max_element(lanes.values.begin(), lanes.values.end());
            INFO(rt::mode_name(mode) << " " << rt::simd::isa_name(isa) << ": lanes " << lo << ".." << hi);
            CHECK(lo > 0.f);
            CHECK(hi <= 1.f);
            CHECK(lo < 1.f);  // secondary rays leave lanes idle somewhere
        }
    }
}

TEST_CASE("AOV false colour: the image above a legend with a colour bar", "[aov]") {
    rt::GreyImage image{20, 6, std::vector<float>(120)};
    for (int i = 0; i < 120; ++i) image.values[std::size_t(i)] = float(i % 20);
    const rt::Rgb8Image pic = rt::false_colour(image, "nodes - per pixel");
    CHECK(pic.width >= rt::text_width("nodes - per pixel", 1));
    CHECK(pic.height > image.height + 10);
    const auto at = [&](int x, int y) { return pic.rgb.data() + 3 * (std::size_t(y) * std::size_t(pic.width) + std::size_t(x)); };
    std::uint8_t lo[3], hi[3];
    rt::viridis(0.0, lo);
    rt::viridis(1.0, hi);
    CHECK(std::memcmp(at(0, 0), lo, 3) == 0);   // the minimum, 0
    CHECK(std::memcmp(at(19, 5), hi, 3) == 0);  // the maximum, 19
    CHECK(rt::legend_number(19) == "19");
    CHECK(rt::legend_number(0.875) == "0.875");
    CHECK(rt::legend_number(1234567.5) == "1.23e+06");
    // The legend's digits are drawn: the band below the image holds light text pixels.
    int light = 0;
    for (int y = image.height; y < pic.height; ++y)
        for (int x = 0; x < pic.width; ++x) light += at(x, y)[0] == 230 && at(x, y)[1] == 230;
    CHECK(light > 50);
}

TEST_CASE("render --aov writes a PNG and a PFM per AOV beside the image", "[aov][cli]") {
    const fs::path dir = scratch_dir("aov_cli");
    fs::copy_file(data_file("divergent.json"), dir / "scene.json");
    REQUIRE(run_raylanes("render scene.json -o out.png --aov nodes,lanes,depth --quiet --threads 2", dir).exit_code == 0);
    for (const char* name : {"nodes", "lanes", "depth"}) {
        INFO(name);
        const fs::path pfm = dir / (std::string("out.aov-") + name + ".pfm");
        const fs::path png = dir / (std::string("out.aov-") + name + ".png");
        REQUIRE(fs::exists(pfm));
        REQUIRE(fs::exists(png));
        const rt::GreyImage values = rt::decode_pfm(file_bytes(pfm), pfm.string());
        CHECK(values.width == 37);
        CHECK(values.height == 23);
        const rt::Image picture = rt::read_image(png.string());
        CHECK(picture.width >= 37);
        CHECK(picture.height > 23);  // the legend
    }
    CHECK(!fs::exists(dir / "out.aov-rays.pfm"));
    // The same values as the library computes, and the same from packet mode.
    const rt::Scene scene = rt::load_scene_file((dir / "scene.json").string());
    const auto aovs = rt::render_aovs(scene, options(Mode::scalar, rt::simd::Isa::scalar, 1), {AovKind::nodes});
    CHECK(first_difference(rt::decode_pfm(file_bytes(dir / "out.aov-nodes.pfm"), "n"), aovs[0].values) == -1);
    REQUIRE(run_raylanes("render scene.json -o packet.png --mode packet --aov nodes --quiet", dir).exit_code == 0);
    CHECK(file_bytes(dir / "packet.aov-nodes.pfm") == file_bytes(dir / "out.aov-nodes.pfm"));

    // A bad name: one line, exit 2, no file.
    const CliRun bad = run_raylanes("render scene.json -o bad.png --aov nodes,walls --quiet", dir);
    CHECK(bad.exit_code == 2);
    CHECK(bad.err.rfind("raylanes: error: --aov:", 0) == 0);
    CHECK(std::count(bad.err.begin(), bad.err.end(), '\n') == 1);
    CHECK(!fs::exists(dir / "bad.png"));
    CHECK(!fs::exists(dir / "bad.aov-nodes.pfm"));
}
