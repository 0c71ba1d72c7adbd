// Checker textures, smooth OBJ normals, area and spot lights, depth of field: known answers worked out by hand, loader errors, same bytes in every mode.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/lens.h"
#include "render/renderer.h"
#include "scene/describe.h"
#include "scene/load.h"
#include "scene/obj_parse.h"
#include "shading/area_light.h"
#include "shading/checker.h"
#include "shading/smooth_normal.h"
#include "test_util.h"

namespace {

using rt::test::scratch_dir;
using rt::test::write_file;

using rt::test::render_with;
using rt::test::scene_error;

namespace fs = std::filesystem;
using V = rt::Vec3<float>;

/// A scene with the given camera extras, render block, materials, lights and objects.
std::string scene_text(const std::string& camera_extra, const std::string& materials, const std::string& lights,
                       const std::string& objects, const std::string& render_extra = "") {
    return R"({ "camera": { "eye": [0, 1, 6], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 45,
              "width": 40, "height": 30)" + camera_extra + R"( },
  "render": { "samples": 1, "sampler": "center", "max_depth": 2, "background": [0, 0, 0],
              "ambient": [0, 0, 0], "shading": "blinn-phong")" + render_extra + R"( },
  "materials": { )" + materials + R"( },
  "lights": [ )" + lights + R"( ],
  "objects": [ )" + objects + R"( ] })";
}

const std::string grey = R"("grey": {"type": "phong", "ka": [0, 0, 0], "kd": [1, 1, 1], "ks": [0, 0, 0], "shininess": 1})";
const std::string one_sphere = R"({"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "grey"})";
const std::string point_light = R"({"type": "point", "position": [5, 5, 5], "intensity": [1, 1, 1]})";

/// Red channel of pixel (x, y).
float red(const rt::Image& image, int x, int y) { return image.rgb[3 * (std::size_t(y) * std::size_t(image.width) + std::size_t(x))]; }

}  // namespace

// ---- checker textures -------------------------------------------------------------------------

TEST_CASE("checker cells by hand: floor(p / size), colour a where i + j + k is even, negative cells included", "[features][checker]") {
    const V a(1.f, 0.f, 0.f), b(0.f, 0.f, 1.f);
    struct Case {
        V p;
        float size;
        bool is_a;
    };
    const Case cases[] = {
        {{0.5f, 0.5f, 0.5f}, 1.f, true},      // cell (0, 0, 0)
        {{1.5f, 0.5f, 0.5f}, 1.f, false},     // (1, 0, 0)
        {{-0.5f, 0.5f, 0.5f}, 1.f, false},    // (-1, 0, 0): floor rounds down, not toward zero
        {{-0.5f, -0.5f, 0.5f}, 1.f, true},    // (-1, -1, 0): sum -2, even
        {{-0.5f, -0.5f, -0.5f}, 1.f, false},  // (-1, -1, -1): sum -3, odd
        {{-1e-6f, 0.f, 0.f}, 1.f, false},     // just below 0 is cell -1
        {{-0.f, 0.f, 0.f}, 1.f, true},        // -0 is cell 0
        {{1.f, 0.f, 0.f}, 1.f, false},        // a cell's low face belongs to it: 1 is cell 1
        {{-2.f, 0.f, 0.f}, 2.f, false},       // -2 / 2 = -1
        {{-2.5f, 0.f, 0.f}, 2.f, true},       // floor(-1.25) = -2
        {{0.3f, 0.f, 0.f}, 0.25f, false},     // floor(1.2) = 1
        {{7.f, -3.f, 12.f}, 4.f, false},      // (1, -1, 3): sum 3, odd
        {{-7.f, -3.f, -12.f}, 4.f, true},     // (-2, -1, -3): sum -6, even
    };
    for (const Case& c : cases) {
        INFO("p " << c.p.x << " " << c.p.y << " " << c.p.z << " size " << c.size);
        const int i = int(std::floor(c.p.x / c.size)), j = int(std::floor(c.p.y / c.size)), k = int(std::floor(c.p.z / c.size));
        const bool even = ((i + j + k) % 2) == 0;
        CHECK(even == c.is_a);  // the table by hand agrees with libm's floor
        const V got = rt::checker(c.p, c.size, a, b);
        CHECK(got.x == (c.is_a ? 1.f : 0.f));
        CHECK(got.z == (c.is_a ? 0.f : 1.f));
    }
}

TEST_CASE("checker cells stay defined far away and for non-finite points", "[features][checker]") {
    const V a(1.f, 1.f, 1.f), b(0.f, 0.f, 0.f);
    // Past 2^30 cells the index is clamped (every float there is an even integer anyway).
    CHECK(rt::checker_cell(3e38f, 1.f) == 1073741824);
    CHECK(rt::checker_cell(-3e38f, 1.f) == -1073741824);
    CHECK(rt::checker_cell(__builtin_inff(), 1.f) == 1073741824);
    CHECK(rt::checker_cell(__builtin_nanf(""), 1.f) == 1073741824);
    CHECK(rt::checker(V(3e38f, 0.f, 0.f), 1.f, a, b).x == 1.f);
}

TEST_CASE("a checker kd reads back, and flat shading shows its two colours", "[features][checker][scene]") {
    const std::string materials =
        R"("floor": {"type": "phong", "ka": {"checker": {"a": [0.1, 0, 0], "b": [0, 0.1, 0], "size": 0.5}},
                     "kd": {"checker": {"a": [1, 0, 0], "b": [0, 0, 1], "size": 2}}, "ks": [0, 0, 0], "shininess": 1})";
    // A floor at y = 0.5 (inside a cell, not on a cell face, where rounding would pick either
    // side) seen from above: the camera looks straight down at (1, 0.5, 1), cell (0, 0, 0).
    const std::string objects =
        R"({"type": "triangle", "vertices": [[-8, 0.5, -8], [-8, 0.5, 8], [8, 0.5, 8]], "material": "floor"},
           {"type": "triangle", "vertices": [[-8, 0.5, -8], [8, 0.5, 8], [8, 0.5, -8]], "material": "floor"})";
    std::string text = scene_text("", materials, "", objects, R"(, "shading": "flat")");
    text.replace(text.find(R"("eye": [0, 1, 6], "look_at": [0, 0, 0], "up": [0, 1, 0])"),
                 std::strlen(R"("eye": [0, 1, 6], "look_at": [0, 0, 0], "up": [0, 1, 0])"),
                 R"("eye": [1, 10, 1], "look_at": [1, 0, 1], "up": [0, 0, -1])");
    text.replace(text.find(R"(, "shading": "blinn-phong")"), std::strlen(R"(, "shading": "blinn-phong")"), "");
    const rt::Scene scene = rt::parse_scene(text, "t.json");
    const rt::Material& m = scene.materials[0];
    CHECK(m.kd.x == 1.f);
    CHECK(m.kd_checker.b.z == 1.f);
    CHECK(m.kd_checker.size == 2.f);
    CHECK(m.ka.x == 0.1f);
    CHECK(m.ka_checker.size == 0.5f);
    std::ostringstream info;
    rt::describe_scene(scene, info);
    CHECK_THAT(info.str(), Catch::Contains("kd checker (b (0, 0, 1), size 2)"));

    const rt::RenderResult r = render_with(scene, rt::Mode::scalar, rt::simd::Isa::scalar, 1);
    // fov 45 at 9.5 above the floor: a pixel spans 2 * 9.5 * tan(22.5 deg) / 30 = 0.262 units, so
    // the centre pixel (20, 15) looks at about (1.13, 0.5, 1.13): cell (0, 0, 0), colour a (red).
    CHECK(red(r.image, 20, 15) == 1.f);
    // Pixel (4, 15) looks at x = 1 + (4.5 - 20) * 0.262 = -3.07: cell x -2, z 0: even, red.
    CHECK(red(r.image, 4, 15) == 1.f);
    // Pixel (12, 15) at x = -0.97: cell -1: odd, blue.
    CHECK(red(r.image, 12, 15) == 0.f);
    CHECK(r.image.rgb[3 * (15 * 40 + 12) + 2] == 1.f);
}

TEST_CASE("checker loader errors name the key path", "[features][checker][scene]") {
    const auto with_kd = [](const std::string& kd) {
        return scene_text("", R"("grey": {"type": "phong", "ka": [0, 0, 0], "kd": )" + kd + R"(, "ks": [0, 0, 0], "shininess": 1})",
                          point_light, one_sphere);
    };
    const std::string size_error = scene_error(with_kd(R"({"checker": {"a": [1, 1, 1], "b": [0, 0, 0], "size": 0}})"));
    CHECK_THAT(size_error, Catch::StartsWith("t.json:5:"));
    CHECK_THAT(size_error, Catch::EndsWith(": materials.grey.kd.checker.size must be > 0, got 0"));
    CHECK_THAT(scene_error(with_kd(R"({"checker": {"a": [1, 1, 1], "b": [0, 0, 0]}})")),
               Catch::Contains("materials.grey.kd.checker.size: missing required key"));
    CHECK_THAT(scene_error(with_kd(R"({"checker": {"a": [1, 1, 1], "b": [0, -1, 0], "size": 1}})")),
               Catch::Contains("materials.grey.kd.checker.b[1] must be >= 0, got -1"));
    CHECK_THAT(scene_error(with_kd(R"({"checkers": {"a": [1, 1, 1], "b": [0, 0, 0], "size": 1}})")),
               Catch::Contains("materials.grey.kd.checkers: unknown key; did you mean \"checker\"?"));
    CHECK_THAT(scene_error(with_kd(R"({"checker": {"a": [1, 1, 1], "b": [0, 0, 0], "size": 1, "c": 2}})")),
               Catch::Contains("materials.grey.kd.checker.c: unknown key"));
    CHECK_THAT(scene_error(with_kd(R"("red")")),
               Catch::Contains("materials.grey.kd must be a colour [r, g, b] or {\"checker\""));
}

// ---- smooth normals ---------------------------------------------------------------------------

TEST_CASE("barycentrics and the interpolated normal by hand", "[features][smooth]") {
    const V a(0.f, 0.f, 0.f), b(1.f, 0.f, 0.f), c(0.f, 1.f, 0.f);
    // p = 0.25 a + 0.25 b + 0.5 c = (0.25, 0.5, 0).
    const rt::Barycentric<float> w = rt::barycentric(a, b, c, V(0.25f, 0.5f, 0.f));
    CHECK(w.alpha == 0.25f);
    CHECK(w.beta == 0.25f);
    CHECK(w.gamma == 0.5f);
    // Vertices: the corner of a triangle is its own normal.
    CHECK(rt::barycentric(a, b, c, b).beta == 1.f);
    // Normals (0,0,1), (1,0,0), (0,1,0) weighted 0.25, 0.25, 0.5: (0.25, 0.5, 0.25) / sqrt(0.375).
    bool valid = false;
    const V n = rt::interpolate_normal(V(0.f, 0.f, 1.f), V(1.f, 0.f, 0.f), V(0.f, 1.f, 0.f), w, valid);
    CHECK(valid);
    CHECK(n.x == Approx(0.408248).epsilon(1e-6));
    CHECK(n.y == Approx(0.816497).epsilon(1e-6));
    CHECK(n.z == Approx(0.408248).epsilon(1e-6));
    // Opposed normals at the midpoint of an edge cancel: no direction, not valid.
    const rt::Barycentric<float> mid{0.5f, 0.5f, 0.f};
    (void)rt::interpolate_normal(V(0.f, 0.f, 1.f), V(0.f, 0.f, -1.f), V(0.f, 1.f, 0.f), mid, valid);
    CHECK_FALSE(valid);
}

TEST_CASE("the terminator rule: a shading normal facing away from the viewer gives way to the geometric one", "[features][smooth]") {
    const V n(0.f, 0.f, 1.f);          // geometric, outward
    const V d(0.f, -0.6f, -0.8f);      // the ray comes down onto the front side (entering)
    const V toward(0.f, 0.6f, 0.8f);   // tilted towards the viewer: kept
    CHECK(rt::shading_normal(n, toward, true, d, true).y == 0.6f);
    const V away(0.f, -0.9f, 0.43589f);  // tilted past the view: d . away = 0.54 - 0.349 > 0
    CHECK(rt::dot(d, away) > 0.f);
    const V got = rt::shading_normal(n, away, true, d, true);
    CHECK(got.x == 0.f);
    CHECK(got.y == 0.f);
    CHECK(got.z == 1.f);
    // A vertex normal on the other side of the surface is flipped to the geometric side first.
    CHECK(rt::shading_normal(n, -toward, true, d, true).z == 0.8f);
    // Lanes not in `use` keep the geometric normal.
    CHECK(rt::shading_normal(n, toward, true, d, false).z == 1.f);
}

TEST_CASE("OBJ vn: per-corner normal indices, quads split with their normals, missing normals flat", "[features][smooth][obj]") {
    rt::ObjMesh mesh;
    REQUIRE(rt::parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvn 1 0 0\nvn 0 1 0\nvn 0.6 0.8 0\n"
                          "f 1//1 2//2 3//3\nf 1/1/4 2/1/3 3/1/2 4/1/1\nf 1 2 3\n",
                          mesh) == "");
    REQUIRE(mesh.normals.size() == 12);
    REQUIRE(mesh.triangle_count() == 4);
    REQUIRE(mesh.corner_normals.size() == 12);
    CHECK(mesh.corner_normals[0] == 0);
    CHECK(mesh.corner_normals[1] == 1);
    CHECK(mesh.corner_normals[2] == 2);
    // The quad (equal diagonals: split 1-3, triangles (0,1,3)? tinyobjloader's rule) keeps each
    // vertex's own normal whatever the split: vertex v has normal 3 - v here.
    for (std::size_t c = 3; c < 9; ++c) CHECK(mesh.corner_normals[c] == 3 - mesh.corners[c]);
    for (std::size_t c = 9; c < 12; ++c) CHECK(mesh.corner_normals[c] == rt::ObjMesh::no_normal);
    // Negative normal indices count back from the normals read so far.
    REQUIRE(rt::parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 1 0\nf 1//-1 2//-2 3//-1\n", mesh) == "");
    CHECK(mesh.corner_normals == std::vector<std::uint32_t>{1, 0, 1});
    // A normal index past the file's normals (either sign) leaves that corner without one.
    REQUIRE(rt::parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//-2\n", mesh) == "");
    CHECK(mesh.corner_normals == std::vector<std::uint32_t>{0, rt::ObjMesh::no_normal, rt::ObjMesh::no_normal});
    CHECK(rt::parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//0 2 3\n", mesh) != "");
}

TEST_CASE("mesh vertex normals load rotated and unit, smooth false and missing normals stay flat", "[features][smooth][scene]") {
    const fs::path dir = scratch_dir("features_test_smooth_load");
    write_file(dir / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 2\nvn 1 0 1\nvn 0 0 0\n"
                                "f 1//1 2//2 3//1\nf 1//1 2//2 4//3\nf 1 3 4\n");
    const auto with = [&](const std::string& mesh_extra) {
        return scene_text("", grey, point_light,
                          one_sphere + R"(, {"type": "triangle", "vertices": [[5, 0, 0], [6, 0, 0], [5, 1, 0]], "material": "grey"},
                          {"type": "mesh", "file": "tri.obj", "material": "grey", "rotate_y": 90)" + mesh_extra + "}");
    };
    const rt::Scene s = rt::parse_scene(with(""), (dir / "t.json").string());
    REQUIRE(s.triangles.size() == 4);
    REQUIRE(s.shading_normals.size() == 4);
    CHECK(s.shading_normals.smooth == std::vector<std::int32_t>{0, 1, 0, 0});  // explicit, smooth, zero normal, no vn
    // rotate_y 90 maps +z to +x: (0, 0, 2) becomes (1, 0, 0) after normalizing; (1, 0, 1) -> (1, 0, -1) / sqrt 2.
    CHECK(s.shading_normals.ax[1] == 1.f);
    CHECK(s.shading_normals.az[1] == 0.f);
    CHECK(s.shading_normals.bx[1] == Approx(0.7071068f));
    CHECK(s.shading_normals.bz[1] == Approx(-0.7071068f));
    std::ostringstream info;
    rt::describe_scene(s, info);
    CHECK_THAT(info.str(), Catch::Contains("1 of them smooth (vertex normals)"));

    const rt::Scene flat = rt::parse_scene(with(R"(, "smooth": false)"), (dir / "t.json").string());
    CHECK(flat.shading_normals.empty());
    CHECK_THAT(scene_error(with(R"(, "smooth": 1)"), (dir / "t.json").string()),
               Catch::Contains("objects[2].smooth must be true or false, got 1"));
}

TEST_CASE("a smooth quad shades like its interpolated normal, a flat one like its face", "[features][smooth][render]") {
    // A unit quad in z = 0 facing the camera, vertex normals tilted +-x at its left and right
    // edges. Directional light from +x: with smooth normals the right half is brighter than the
    // left; flat, both halves are equal (n.l the same everywhere).
    const fs::path dir = scratch_dir("features_test_smooth_render");
    write_file(dir / "quad.obj", "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvn -0.6 0 0.8\nvn 0.6 0 0.8\n"
                                 "f 1//1 2//2 3//2\nf 1//1 3//2 4//1\n");
    const auto scene_for = [&](const std::string& extra) {
        std::string text = scene_text("", grey, R"({"type": "directional", "direction": [-1, 0, -1], "intensity": [0.5, 0.5, 0.5]})",
                                      R"({"type": "mesh", "file": "quad.obj", "material": "grey")" + extra + "}");
        text.replace(text.find("[0, 1, 6]"), 9, "[0, 0, 4]");
        return rt::parse_scene(text, (dir / "t.json").string());
    };
    const rt::RenderResult smooth = render_with(scene_for(""), rt::Mode::scalar, rt::simd::Isa::scalar, 1);
    const rt::RenderResult flat = render_with(scene_for(R"(, "smooth": false)"), rt::Mode::scalar, rt::simd::Isa::scalar, 1);
    // Flat: n = (0, 0, 1), l = (1, 0, 1)/sqrt 2: kd I n.l = 0.5 / sqrt 2 = 0.35355 everywhere on the quad.
    CHECK(red(flat.image, 14, 15) == Approx(0.353553f).epsilon(1e-5));
    CHECK(red(flat.image, 25, 15) == Approx(0.353553f).epsilon(1e-5));
    // Smooth: at x the normal interpolates (-0.6, 0, 0.8) and (0.6, 0, 0.8) by (1 - x)/2, (1 + x)/2 (along y = 0 the
    // two triangles agree), so n = normalize(0.6 x, 0, 0.8). Pixel 25's centre looks at x = 0.4 * ...: check the
    // ordering and the exact value at the quad's centre column (x = 0 between pixels 19 and 20: both near 0.8 l.z).
    CHECK(red(smooth.image, 25, 15) > red(flat.image, 25, 15));
    CHECK(red(smooth.image, 14, 15) < red(flat.image, 14, 15));
    const float x25 = (25.5f / 20.f - 1.f) * std::tan(22.5f * 3.14159265f / 180.f) * (40.f / 30.f) * 4.f;
    const float nx = 0.6f * x25, nz = 0.8f, len = std::sqrt(nx * nx + nz * nz);
    CHECK(red(smooth.image, 25, 15) == Approx(0.5f * (nx + nz) / len / std::sqrt(2.f)).epsilon(2e-3));
}

// ---- area and spot lights ---------------------------------------------------------------------

TEST_CASE("area light samples: one jittered point in each of the n x n strata", "[features][area]") {
    const rt::Float3 corner{-1.f, 3.f, -2.f}, edge_u{2.f, 0.f, 0.f}, edge_v{0.f, 0.f, 4.f};
    for (std::uint32_t key : {0u, 1u, 123456789u}) {
        for (int s = 0; s < 16; ++s) {
            const V p = rt::area_light_point<float>(corner, edge_u, edge_v, 4, s, 7, 0, key);
            INFO("key " << key << " sample " << s);
            CHECK(p.y == 3.f);
            // stratum (s mod 4, s div 4): x in [-1 + 0.5 i, -1 + 0.5 (i + 1)], z in [-2 + j, -1 + j].
            const float i = float(s % 4), j = float(s / 4);
            CHECK(p.x >= -1.f + 0.5f * i);
            CHECK(p.x <= -1.f + 0.5f * (i + 1.f));
            CHECK(p.z >= -2.f + j);
            CHECK(p.z <= -1.f + j);
        }
    }
    // Different lights and keys draw different jitter.
    CHECK(rt::area_light_point<float>(corner, edge_u, edge_v, 4, 0, 7, 0, 5u).x !=
          rt::area_light_point<float>(corner, edge_u, edge_v, 4, 0, 7, 1, 5u).x);
}

TEST_CASE("spot cone by hand: in at 29 degrees off the axis, out at 31, for a 30 degree half-angle", "[features][spot]") {
    const float cos30 = float(std::cos(30.0 * 3.14159265358979323846 / 180.0));
    const rt::Float3 axis{0.f, -1.f, 0.f};
    const auto to_light_at = [](double degrees) {  // from the point up to the light
        const double r = degrees * 3.14159265358979323846 / 180.0;
        return V(float(-std::sin(r)), float(std::cos(r)), 0.f);
    };
    CHECK(rt::in_spot_cone(to_light_at(0.0), axis, cos30));
    CHECK(rt::in_spot_cone(to_light_at(29.0), axis, cos30));
    CHECK_FALSE(rt::in_spot_cone(to_light_at(31.0), axis, cos30));
    CHECK_FALSE(rt::in_spot_cone(to_light_at(150.0), axis, cos30));

    // Rendered: a spot 4 above a floor, 30 degrees: a lit disc of radius 4 tan 30 = 2.309.
    const std::string objects =
        R"({"type": "triangle", "vertices": [[-8, 0, -8], [-8, 0, 8], [8, 0, 8]], "material": "grey"},
           {"type": "triangle", "vertices": [[-8, 0, -8], [8, 0, 8], [8, 0, -8]], "material": "grey"})";
    std::string text = scene_text("", grey, R"({"type": "spot", "position": [0, 4, 0], "direction": [0, -1, 0], "angle": 30, "intensity": [1, 1, 1]})", objects);
    text.replace(text.find(R"("eye": [0, 1, 6], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 45)"),
                 std::strlen(R"("eye": [0, 1, 6], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 45)"),
                 R"("eye": [0, 10, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 45)");
    const rt::Scene scene = rt::parse_scene(text, "t.json");
    CHECK(scene.lights[0].cos_angle == cos30);
    const rt::RenderResult r = render_with(scene, rt::Mode::scalar, rt::simd::Isa::scalar, 1);
    // Row 15 (z ~ 0.14): x of column i is (i + 0.5 - 20) * 8.284 / 30. Inside the disc: lit.
    const auto x_of = [](int i) { return (float(i) + 0.5f - 20.f) * 8.2842712f / 30.f; };
    for (int i = 0; i < 40; ++i) {
        const float x = x_of(i);
        if (std::fabs(x) < 2.1f) CHECK(red(r.image, i, 15) > 0.f);
        if (std::fabs(x) > 2.5f) CHECK(red(r.image, i, 15) == 0.f);
    }
}

namespace {

/// Penumbra pixels of the middle row of a floor lit by a square area light of side `w`,
/// centred over x = -3 at height 3, past an occluding half-plane x < 0 at height 1: pixels
/// whose light is partly blocked (0 < shadowed < unshadowed).
int penumbra_pixels(float w) {
    const auto scene_for = [&](bool shadows) {
        const std::string lights = R"({"type": "area", "corner": [)" + std::to_string(-3.f - w / 2) + ", 3, " +
                                   std::to_string(-w / 2) + R"(], "edge_u": [)" + std::to_string(w) +
                                   R"(, 0, 0], "edge_v": [0, 0, )" + std::to_string(w) +
                                   R"(], "intensity": [1, 1, 1], "samples": 256})";
        const std::string objects =
            R"({"type": "triangle", "vertices": [[-50, 0, -50], [-50, 0, 50], [50, 0, 50]], "material": "grey"},
               {"type": "triangle", "vertices": [[-50, 0, -50], [50, 0, 50], [50, 0, -50]], "material": "grey"},
               {"type": "triangle", "vertices": [[-50, 1, -50], [-50, 1, 50], [0, 1, 50]], "material": "grey"},
               {"type": "triangle", "vertices": [[-50, 1, -50], [0, 1, 50], [0, 1, -50]], "material": "grey"})";
        // 200 x 2 pixels looking straight down from height 10 at x = 1.5: tan(fov_y / 2) = 0.002
        // makes the 200 columns span 4 units of floor (50 pixels per unit), x from -0.5 to 3.5.
        std::string text = scene_text("", grey, lights, objects, shadows ? "" : R"(, "shadows": false)");
        const std::string view = R"("eye": [0, 1, 6], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 45,
              "width": 40, "height": 30)";
        text.replace(text.find(view), view.size(),
                     R"("eye": [1.5, 10, 0], "look_at": [1.5, 0, 0], "up": [0, 0, -1], "fov_y": 0.2291831, "width": 200, "height": 2)");
        return rt::parse_scene(text, "t.json");
    };
    const rt::RenderResult shadowed = render_with(scene_for(true), rt::Mode::wavefront, rt::simd::Isa::scalar, 2);
    const rt::RenderResult lit = render_with(scene_for(false), rt::Mode::wavefront, rt::simd::Isa::scalar, 2);
    int count = 0;
    // Columns from 20 on see the floor (nearer ones see the occluder's top).
    for (int i = 20; i < 200; ++i) {
        const float s = red(shadowed.image, i, 0), l = red(lit.image, i, 0);
        if (s > 0.f && s < l) ++count;
    }
    return count;
}

}  // namespace

TEST_CASE("a penumbra widens with the light: w h / (H - h) by similar triangles", "[features][area][render]") {
    // A floor point x sees light point xl past the occluder's edge (x = 0, height h = 1) iff the
    // segment crosses height 1 at x + (xl - x) h / H >= 0 with H = 3: x >= -xl h / (H - h) = -xl / 2.
    // xl spans [-3 - w/2, -3 + w/2], so the penumbra is x in [(3 - w/2)/2, (3 + w/2)/2]:
    // w / 2 units = 25 w pixels at 50 pixels per unit.
    const int narrow = penumbra_pixels(1.f), wide = penumbra_pixels(2.f);
    INFO("penumbra pixels: light 1 -> " << narrow << ", light 2 -> " << wide);
    // The edges of a penumbra see only a sliver of the light, which 16 x 16 strata may miss:
    // a few pixels of slack at each end.
    CHECK(std::abs(narrow - 25) <= 3);
    CHECK(std::abs(wide - 50) <= 3);
    CHECK(wide > narrow + 20);
}

TEST_CASE("area and spot light loader: samples a perfect square, edges non-zero, angle above 0 and at most 180", "[features][area][spot][scene]") {
    const auto with_light = [](const std::string& light) { return scene_text("", grey, light, one_sphere); };
    const std::string area = R"({"type": "area", "corner": [0, 4, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "intensity": [1, 1, 1], "samples": )";
    const rt::Scene s = rt::parse_scene(with_light(area + "9}"), "t.json");
    CHECK(s.lights[0].type == rt::LightType::area);
    CHECK(s.lights[0].samples == 9);
    CHECK(s.lights[0].strata == 3);
    std::ostringstream info;
    rt::describe_scene(s, info);
    CHECK_THAT(info.str(), Catch::Contains("1 area with 9 samples in all"));
    CHECK_THAT(info.str(), Catch::Contains("9 shadow rays per hit"));
    CHECK_THAT(scene_error(with_light(area + "8}")), Catch::Contains("lights[0].samples must be a perfect square (strata x strata over the rectangle), got 8"));
    CHECK_THAT(scene_error(with_light(area + "0}")), Catch::Contains("lights[0].samples must be an integer in 1..1048576, got 0"));
    CHECK_THAT(scene_error(with_light(R"({"type": "area", "corner": [0, 4, 0], "edge_u": [0, 0, 0], "edge_v": [0, 0, 1], "intensity": [1, 1, 1], "samples": 4})")),
               Catch::Contains("lights[0].edge_u must not be zero-length"));
    CHECK_THAT(scene_error(with_light(R"({"type": "area", "corner": [0, 4, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "intensity": [1, 1, 1]})")),
               Catch::Contains("lights[0].samples: missing required key"));
    const std::string spot = R"({"type": "spot", "position": [0, 4, 0], "direction": [0, -2, 0], "intensity": [1, 1, 1], "angle": )";
    const rt::Scene sp = rt::parse_scene(with_light(spot + "90}"), "t.json");
    CHECK(sp.lights[0].direction.y == -1.f);
    CHECK(sp.lights[0].cos_angle == Approx(0.f).margin(1e-7));
    CHECK_THAT(scene_error(with_light(spot + "0}")), Catch::Contains("lights[0].angle must be in (0, 180] degrees (the cone's half-angle), got 0"));
    CHECK_THAT(scene_error(with_light(spot + "181}")), Catch::Contains("lights[0].angle must be in (0, 180] degrees"));
    CHECK_THAT(scene_error(with_light(R"({"type": "spot", "position": [0, 4, 0], "direction": [0, 0, 0], "intensity": [1, 1, 1], "angle": 20})")),
               Catch::Contains("lights[0].direction must not be zero-length"));
    CHECK_THAT(scene_error(with_light(R"({"type": "spotlight", "position": [0, 4, 0]})")), Catch::Contains("did you mean \"spot\""));
}

// ---- depth of field ---------------------------------------------------------------------------

TEST_CASE("thin lens: every ray of a pixel passes through its point on the plane of focus, from inside the lens", "[features][dof]") {
    rt::CameraFrame cam;
    cam.eye = {0.f, 0.f, 0.f};
    cam.forward = {0.f, 0.f, -1.f};
    cam.right = {1.f, 0.f, 0.f};
    cam.up = {0.f, 1.f, 0.f};
    cam.half_h = 0.5f;
    cam.half_w = 0.5f;
    cam.width = cam.height = 64;
    cam.aperture = 0.8f;
    cam.focus_distance = 4.f;
    const rt::Ray<float> pinhole = rt::camera_ray<float>(cam, 40.5f, 10.5f);
    const V focus = pinhole.dir * (4.f / -pinhole.dir.z);
    for (std::uint32_t s = 0; s < 64; ++s) {
        const rt::Ray<float> r = rt::lens_ray<float>(cam, pinhole, 7u, s, 3u);
        INFO("sample " << s);
        CHECK(r.org.z == 0.f);
        CHECK(r.org.x * r.org.x + r.org.y * r.org.y <= 0.4f * 0.4f * 1.0001f);
        const float t = 4.f / -r.dir.z;  // to the plane z = -4
        CHECK(r.org.x + r.dir.x * t == Approx(focus.x).margin(1e-5));
        CHECK(r.org.y + r.dir.y * t == Approx(focus.y).margin(1e-5));
    }
    // The concentric map covers the disc: the four quadrants are all reached.
    int quadrants[4] = {0, 0, 0, 0};
    for (std::uint32_t s = 0; s < 64; ++s) {
        const rt::Ray<float> r = rt::lens_ray<float>(cam, pinhole, 7u, s, 3u);
        ++quadrants[(r.org.x > 0.f ? 1 : 0) + (r.org.y > 0.f ? 2 : 0)];
    }
    for (int q : quadrants) CHECK(q > 4);
    float sine = 0.f, cosine = 0.f;
    rt::sin_cos_quarter(0.785398163f, sine, cosine);
    CHECK(sine == Approx(0.70710678f).epsilon(1e-6));
    CHECK(cosine == Approx(0.70710678f).epsilon(1e-6));
}

namespace {

/// Pixels of row 0 that see any of a white sphere of radius `r` on the axis at distance `d`
/// (flat shading, black background), with the camera focused at 5 through a lens of
/// diameter `aperture`: 200 x 2 pixels spanning 2 units of the plane of focus (100 per unit).
int blur_extent(float d, float r, float aperture) {
    const std::string text = R"({ "camera": { "eye": [0, 0, 0], "look_at": [0, 0, -5], "up": [0, 1, 0],
        "fov_y": 0.2291831, "width": 200, "height": 2, "aperture": )" + std::to_string(aperture) + R"(, "focus_distance": 5 },
      "render": { "samples": 1024, "sampler": "random", "max_depth": 0, "background": [0, 0, 0],
                  "ambient": [0, 0, 0], "shading": "flat" },
      "materials": { "white": {"type": "phong", "ka": [0, 0, 0], "kd": [1, 1, 1], "ks": [0, 0, 0], "shininess": 1} },
      "objects": [ {"type": "sphere", "center": [0, 0, )" + std::to_string(-d) + R"(], "radius": )" + std::to_string(r) +
                             R"(, "material": "white"} ] })";
    const rt::RenderResult out = render_with(rt::parse_scene(text, "t.json"), rt::Mode::wavefront, rt::simd::Isa::scalar, 2);
    int count = 0;
    for (int i = 0; i < 200; ++i) count += red(out.image, i, 0) > 0.f ? 1 : 0;
    return count;
}

}  // namespace

TEST_CASE("circle of confusion: a point at distance d blurs to aperture |d - f| / d on the plane of focus", "[features][dof][render]") {
    // A point P on the axis at distance d, seen through lens point L (lateral offset l, |l| <= A/2):
    // the ray L -> P meets the plane of focus (distance f) at l + (P - l) f / d, laterally
    // l (1 - f / d): a disc of diameter A |d - f| / d. A sphere of radius r adds its own
    // image, 2 r f / d (what the pinhole sees), so the blurred extent is the sum.
    // Behind the focus: d = 10, A = 1: 0.5 units = 50 pixels wider than the pinhole's image.
    const int sharp_far = blur_extent(10.f, 0.2f, 0.f), blurred_far = blur_extent(10.f, 0.2f, 1.f);
    INFO("d = 10: pinhole " << sharp_far << " px, aperture 1: " << blurred_far << " px");
    CHECK(std::abs(sharp_far - 20) <= 2);
    CHECK(std::abs(blurred_far - sharp_far - 50) <= 4);
    // In front of it: d = 2.5, A = 0.5: 0.5 * 2.5 / 2.5 = 0.5 units, again 50 pixels.
    const int sharp_near = blur_extent(2.5f, 0.1f, 0.f), blurred_near = blur_extent(2.5f, 0.1f, 0.5f);
    INFO("d = 2.5: pinhole " << sharp_near << " px, aperture 0.5: " << blurred_near << " px");
    CHECK(std::abs(sharp_near - 40) <= 2);
    CHECK(std::abs(blurred_near - sharp_near - 50) <= 4);
    // On the plane of focus: as sharp as the pinhole (a small sphere: its silhouette lies there).
    CHECK(std::abs(blur_extent(5.f, 0.05f, 1.f) - blur_extent(5.f, 0.05f, 0.f)) <= 2);
}

TEST_CASE("camera aperture and focus_distance: defaults, read back, errors", "[features][dof][scene]") {
    const rt::Scene pinhole = rt::parse_scene(scene_text("", grey, point_light, one_sphere), "t.json");
    CHECK(pinhole.camera.aperture == 0.f);
    CHECK(pinhole.camera.focus_distance == float(std::sqrt(37.0)));  // |(0,0,0) - (0,1,6)|
    const rt::Scene lens = rt::parse_scene(scene_text(R"(, "aperture": 0.25, "focus_distance": 3)", grey, point_light, one_sphere), "t.json");
    CHECK(lens.camera.aperture == 0.25f);
    CHECK(lens.camera.focus_distance == 3.f);
    std::ostringstream info;
    rt::describe_scene(lens, info);
    CHECK_THAT(info.str(), Catch::Contains("depth of field: aperture 0.25, focus_distance 3"));
    CHECK_THAT(scene_error(scene_text(R"(, "aperture": -1)", grey, point_light, one_sphere)),
               Catch::Contains("camera.aperture must be >= 0, got -1"));
    CHECK_THAT(scene_error(scene_text(R"(, "focus_distance": 0)", grey, point_light, one_sphere)),
               Catch::Contains("camera.focus_distance must be > 0, got 0"));
    CHECK_THAT(scene_error(scene_text(R"(, "apperture": 1)", grey, point_light, one_sphere)),
               Catch::Contains("camera.apperture: unknown key; did you mean \"aperture\"?"));
}

// ---- the extras scenes ------------------------------------------------------------------------

TEST_CASE("every scenes/extras scene renders the same bits in every mode, ISA and thread count", "[features][render][image]") {
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(RT_SOURCE_DIR "/scenes/extras"))
        if (e.path().extension() == ".json") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    REQUIRE(files.size() >= 5);
    for (const std::string& file : files) {
        rt::Scene scene = rt::load_scene_file(file);
        // Small, but with the scene's own samples (up to 4) and every area-light sample.
        const double aspect = double(scene.camera.height) / double(scene.camera.width);
        scene.camera.width = 48;
        scene.camera.height = std::max(1, int(std::lround(48 * aspect)));
        if (scene.render.samples > 4) scene.render.samples = scene.render.sampler == rt::Sampler::jittered ? 4 : 3;
        const rt::RenderResult reference = render_with(scene, rt::Mode::scalar, rt::simd::Isa::scalar, 1);
        for (rt::simd::Isa isa : rt::simd::built_isas()) {
            if (!rt::simd::cpu_supports(isa)) continue;
            for (rt::Mode mode : {rt::Mode::packet, rt::Mode::wavefront}) {
                for (int threads : {1, 2}) {
                    INFO(file << " mode " << rt::mode_name(mode) << " isa " << rt::simd::isa_name(isa) << " threads " << threads);
                    const rt::RenderResult r = render_with(scene, mode, isa, threads);
                    CHECK(std::memcmp(r.image.rgb.data(), reference.image.rgb.data(), reference.image.rgb.size() * sizeof(float)) == 0);
                }
            }
        }
    }
}
