// Mesh objects: OBJ files placed by scale, rotate_y and translate; degenerate faces skipped; bad files as rt::Error (docs/scene-format.md).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "core/error.h"
#include "scene/load.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

using rt::test::scratch_dir;

void write_file(const fs::path& path, const std::string& text) {
    fs::create_directories(path.parent_path());
    std::ofstream(path, std::ios::binary) << text;
}

/// The mesh object as line 6 of the scene, its "file" value starting at column 30.
std::string mesh_line(const std::string& file, const std::string& extra = "") {
    return R"(    {"type": "mesh", "file": ")" + file + R"(", "material": "m")" + extra + "}";
}
constexpr int file_line = 6, file_column = 30;

/// A valid scene whose only object is `object` (on line 6).
std::string scene_with(const std::string& object) {
    return R"({
  "camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 45, "width": 8, "height": 8},
  "render": {"samples": 1, "sampler": "center", "max_depth": 1, "background": [0, 0, 0], "ambient": [0, 0, 0], "shading": "flat"},
  "materials": {"m": {"type": "mirror", "km": [1, 1, 1]}},
  "objects": [
)" + object + "\n  ]\n}\n";
}

/// The scene at `dir`/scene.json with one mesh object `file` (relative to `dir`).
rt::Scene load_mesh_scene(const fs::path& dir, const std::string& file, const std::string& extra = "") {
    return rt::parse_scene(scene_with(mesh_line(file, extra)), (dir / "scene.json").string());
}

/// The message of the rt::Error that loading throws (its exit code must be 2), or "no error".
std::string error_of(const fs::path& dir, const std::string& file) {
    try {
        (void)load_mesh_scene(dir, file);
    } catch (const rt::Error& e) {
        CHECK(e.exit_code() == 2);
        return e.what();
    }
    return "no error";
}

/// What every mesh error starts with: "DIR/scene.json:6:30: objects[0].file: cannot load mesh "FILE": ".
std::string prefix(const fs::path& dir, const std::string& file) {
    return (dir / "scene.json").string() + ":" + std::to_string(file_line) + ":" + std::to_string(file_column) +
           ": objects[0].file: cannot load mesh \"" + file + "\": ";
}

using Point = std::tuple<float, float, float>;

/// Corner k (0 = a, 1 = b, 2 = c) of triangle i.
Point corner(const rt::Triangles& t, std::size_t i, int k) {
    if (k == 0) return {t.ax[i], t.ay[i], t.az[i]};
    if (k == 1) return {t.bx[i], t.by[i], t.bz[i]};
    return {t.cx[i], t.cy[i], t.cz[i]};
}

/// Area of triangle i, in double.
double area(const rt::Triangles& t, std::size_t i) {
    const double e1x = t.bx[i] - t.ax[i], e1y = t.by[i] - t.ay[i], e1z = t.bz[i] - t.az[i];
    const double e2x = t.cx[i] - t.ax[i], e2y = t.cy[i] - t.ay[i], e2z = t.cz[i] - t.az[i];
    const double x = e1y * e2z - e1z * e2y, y = e1z * e2x - e1x * e2z, z = e1x * e2y - e1y * e2x;
    return 0.5 * std::sqrt(x * x + y * y + z * z);
}

const std::string quad_obj = "# a unit quad in z = 0, counter-clockwise seen from +z\n"
                             "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";

}  // namespace

TEST_CASE("a quad becomes two triangles, placed by scale, rotate_y and translate", "[mesh]") {
    const fs::path dir = scratch_dir("mesh_test_quad");
    write_file(dir / "meshes" / "quad.obj", quad_obj);

    SECTION("untransformed: the file's coordinates, and a normal that follows the winding") {
        const rt::Scene s = load_mesh_scene(dir, "meshes/quad.obj");
        REQUIRE(s.triangles.size() == 2);
        CHECK(s.degenerate_triangles_skipped == 0);
        std::set<Point> corners;
        for (std::size_t i = 0; i < 2; ++i) {
            for (int k = 0; k < 3; ++k) corners.insert(corner(s.triangles, i, k));
            CHECK(s.triangles.nx[i] == 0.f);
            CHECK(s.triangles.ny[i] == 0.f);
            CHECK(s.triangles.nz[i] == 1.f);
            CHECK(s.triangles.material[i] == 0);
        }
        CHECK(corners == std::set<Point>{{0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {1.f, 1.f, 0.f}, {0.f, 1.f, 0.f}});
    }

    SECTION("scale 2, rotate_y 90, translate [1, 2, 3]: (x, y, z) -> (1 + 2z, 2 + 2y, 3 - 2x), exactly") {
        const rt::Scene s = load_mesh_scene(dir, "meshes/quad.obj", R"(, "scale": 2, "rotate_y": 90, "translate": [1, 2, 3])");
        REQUIRE(s.triangles.size() == 2);
        std::set<Point> corners;
        for (std::size_t i = 0; i < 2; ++i) {
            for (int k = 0; k < 3; ++k) corners.insert(corner(s.triangles, i, k));
            // +z turned 90 degrees about +y (right-handed) is +x.
            CHECK(s.triangles.nx[i] == 1.f);
            CHECK(s.triangles.ny[i] == 0.f);
            CHECK(s.triangles.nz[i] == 0.f);
        }
        CHECK(corners == std::set<Point>{{1.f, 2.f, 3.f}, {1.f, 2.f, 1.f}, {1.f, 4.f, 1.f}, {1.f, 4.f, 3.f}});
    }

    SECTION("rotate_y -270 is rotate_y 90, and rotate_y 180 negates x and z") {
        const rt::Scene s = load_mesh_scene(dir, "meshes/quad.obj", R"(, "rotate_y": -270)");
        std::set<Point> corners;
        for (std::size_t i = 0; i < 2; ++i)
            for (int k = 0; k < 3; ++k) corners.insert(corner(s.triangles, i, k));
        CHECK(corners == std::set<Point>{{0.f, 0.f, 0.f}, {0.f, 0.f, -1.f}, {0.f, 1.f, -1.f}, {0.f, 1.f, 0.f}});
        const rt::Scene r = load_mesh_scene(dir, "meshes/quad.obj", R"(, "rotate_y": 180)");
        corners.clear();
        for (std::size_t i = 0; i < 2; ++i)
            for (int k = 0; k < 3; ++k) corners.insert(corner(r.triangles, i, k));
        CHECK(corners == std::set<Point>{{0.f, 0.f, 0.f}, {-1.f, 0.f, 0.f}, {-1.f, 1.f, 0.f}, {0.f, 1.f, 0.f}});
    }

    SECTION("rotate_y 30: x' = x cos + z sin, z' = -x sin + z cos, in double, then rounded to float") {
        write_file(dir / "tri.obj", "v 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n");
        const rt::Scene s = load_mesh_scene(dir, "tri.obj", R"(, "scale": 2, "rotate_y": 30, "translate": [1, 2, 3])");
        REQUIRE(s.triangles.size() == 1);
        const double c = std::sqrt(3.0) / 2, h = 0.5;  // cos 30, sin 30
        // a = (1,0,0) -> scaled (2,0,0) -> (2c, 0, -2h) -> (1 + 2c, 2, 3 - 1)
        CHECK(s.triangles.ax[0] == Approx(float(1 + 2 * c)).epsilon(1e-7));
        CHECK(s.triangles.ay[0] == 2.f);
        CHECK(s.triangles.az[0] == Approx(float(3 - 2 * h)).epsilon(1e-7));
        // b = (0,1,0) -> (0,2,0): on the axis, only translated
        CHECK(std::make_tuple(s.triangles.bx[0], s.triangles.by[0], s.triangles.bz[0]) == Point{1.f, 4.f, 3.f});
        // c = (0,0,1) -> (0,0,2) -> (2h, 0, 2c) -> (1 + 1, 2, 3 + 2c)
        CHECK(s.triangles.cx[0] == Approx(float(1 + 2 * h)).epsilon(1e-7));
        CHECK(s.triangles.cy[0] == 2.f);
        CHECK(s.triangles.cz[0] == Approx(float(3 + 2 * c)).epsilon(1e-7));
    }

    SECTION("an absolute path is used as it is") {
        const rt::Scene s = load_mesh_scene(scratch_dir("mesh_test_quad_elsewhere"), (dir / "meshes" / "quad.obj").string());
        CHECK(s.triangles.size() == 2);
    }
}

TEST_CASE("a pentagon becomes three triangles that cover it", "[mesh]") {
    const fs::path dir = scratch_dir("mesh_test_pentagon");
    // Convex, counter-clockwise seen from +z; shoelace area (0 + 1 + 1.58 + 0.98 + 0) / 2 = 1.78.
    write_file(dir / "pentagon.obj", "v 0 0 0\nv 1 0 0\nv 1.3 1 0\nv 0.5 1.6 0\nv -0.3 1 0\nf 1 2 3 4 5\n");
    const rt::Scene s = load_mesh_scene(dir, "pentagon.obj", R"(, "translate": [0, 0, -1])");
    REQUIRE(s.triangles.size() == 3);
    CHECK(s.degenerate_triangles_skipped == 0);
    double total = 0;
    for (std::size_t i = 0; i < 3; ++i) {
        total += area(s.triangles, i);
        CHECK(s.triangles.nz[i] == 1.f);
        CHECK(s.triangles.az[i] == -1.f);
    }
    CHECK(total == Approx(1.78).epsilon(1e-6));
}

TEST_CASE("degenerate mesh faces are skipped and counted, not errors", "[mesh]") {
    const fs::path dir = scratch_dir("mesh_test_degenerate");
    write_file(dir / "mixed.obj",
               "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\n"
               "f 1 2 3\n"    // fine
               "f 1 1 2\n"    // a repeated corner
               "f 1 2 4\n"    // collinear
               "f 1 2\n"      // only two corners
               "f 3 2 1\n");  // fine, facing the other way
    const rt::Scene s = load_mesh_scene(dir, "mixed.obj");
    CHECK(s.triangles.size() == 2);
    CHECK(s.degenerate_triangles_skipped == 3);
    CHECK(s.triangles.nz[0] == 1.f);
    CHECK(s.triangles.nz[1] == -1.f);

    SECTION("two meshes add up") {
        const rt::Scene two = rt::parse_scene(scene_with(mesh_line("mixed.obj") + ",\n" + mesh_line("mixed.obj")),
                                              (dir / "scene.json").string());
        CHECK(two.triangles.size() == 4);
        CHECK(two.degenerate_triangles_skipped == 6);
    }
    SECTION("but a mesh with no usable triangle at all is an error") {
        write_file(dir / "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 3 2 1\n");
        CHECK(error_of(dir, "flat.obj") == prefix(dir, "flat.obj") + "all 2 of its triangles are degenerate (zero area)");
    }
}

TEST_CASE("missing materials and other harmless OBJ warnings are not errors", "[mesh]") {
    const fs::path dir = scratch_dir("mesh_test_warnings");
    write_file(dir / "box.obj", "mtllib no_such.mtl\nusemtl Nowhere\ng\n" + quad_obj +
                                    "vt 0 0\nvn 0 0 1\nl 1 2\np 3\ns off\no thing\nf 1/1/1 2/1/1 3/1/1\n");
    const rt::Scene s = load_mesh_scene(dir, "box.obj");
    CHECK(s.triangles.size() == 3);
    CHECK(s.degenerate_triangles_skipped == 0);
}

TEST_CASE("a bad mesh file is an rt::Error at the file value, naming the file and what is wrong", "[mesh]") {
    const fs::path dir = scratch_dir("mesh_test_bad");
    const auto bad = [&](const std::string& name, const std::string& text) {
        write_file(dir / name, text);
        return error_of(dir, name);
    };

    SECTION("missing, or a folder") {
        CHECK(error_of(dir, "missing.obj") ==
              prefix(dir, "missing.obj") + "cannot read " + (dir / "missing.obj").string() + ": No such file or directory");
        fs::create_directories(dir / "folder.obj");
        CHECK(error_of(dir, "folder.obj") ==
              prefix(dir, "folder.obj") + "cannot read " + (dir / "folder.obj").string() + ": Is a directory");
    }
    SECTION("vertex indices out of range, with the OBJ line") {
        CHECK(bad("high.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 9\n") ==
              prefix(dir, "high.obj") + "line 5: face vertex index 9 is out of range (the file has 3 vertices)");
        // A quad: tinyobjloader itself would drop it with only a warning.
        CHECK(bad("quad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 3 7/1/1\n") ==
              prefix(dir, "quad.obj") + "line 5: face vertex index 7 is out of range (the file has 3 vertices)");
        // A negative index counts back from the vertices read so far: -3 is too far on line 3.
        CHECK(bad("relative.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n") ==
              prefix(dir, "relative.obj") + "line 3: face vertex index -3 is out of range (the file has 3 vertices)");
        CHECK(bad("pentagon.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4 1000000\n") ==
              prefix(dir, "pentagon.obj") + "line 5: face vertex index 1000000 is out of range (the file has 4 vertices)");
    }
    SECTION("malformed face corners, with the OBJ line (more in obj_strict_test.cpp)") {
        const std::string rule = " is not i, i/j, i//k or i/j/k with non-zero integer indices";
        CHECK(bad("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n") ==
              prefix(dir, "zero.obj") + "line 4: face corner \"0\"" + rule);
        CHECK(bad("word.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 three\n") ==
              prefix(dir, "word.obj") + "line 4: face corner \"three\"" + rule);
    }
    SECTION("no triangles: empty, garbage, binary, only points") {
        const std::string none = "no triangles: the file has 0 vertices and no faces";
        CHECK(bad("empty.obj", "") == prefix(dir, "empty.obj") + none);
        CHECK(bad("garbage.obj", "this is not\nan OBJ file {at all}\n") == prefix(dir, "garbage.obj") + none);
        CHECK(bad("binary.obj", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR\xff\xfe", 18)) ==
              prefix(dir, "binary.obj") + "line 3: a NUL byte: this is not a text OBJ file");
        CHECK(bad("points.obj", "v 0 0 0\nv 1 0 0\np 1 2\n") ==
              prefix(dir, "points.obj") + "no triangles: the file has 2 vertices and no faces");
        CHECK(bad("short.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n") ==
              prefix(dir, "short.obj") +
                  "no triangles: none of its faces has 3 or more vertices that tinyobjloader could triangulate");
    }
    SECTION("coordinates that are not finite in 32-bit floats") {
        CHECK(bad("huge.obj", "v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n") ==
              prefix(dir, "huge.obj") + "vertex 1 is not finite in 32-bit floats (after scale, rotate_y and translate)");
        CHECK(bad("large.obj", "v 0 0 0\nv 1e20 0 0\nv 0 1e20 0\nf 1 2 3\n") ==
              prefix(dir, "large.obj") +
                  "triangle 1 (vertices 1, 2, 3) has a normal that is not finite in 32-bit floats (coordinates too large)");
    }
    SECTION("the mesh keys are checked before the file is read") {
        const std::string line = mesh_line("missing.obj", R"(, "scale": -1)");
        try {
            (void)rt::parse_scene(scene_with(line), (dir / "scene.json").string());
            FAIL("no error");
        } catch (const rt::Error& e) {
            CHECK(std::string(e.what()) == (dir / "scene.json").string() + ":6:" + std::to_string(line.find("-1") + 1) +
                                               ": objects[0].scale must be > 0, got -1");
        }
    }
}

TEST_CASE("every OBJ model of assimp's test set loads or is an rt::Error", "[mesh]") {
    const fs::path models = "/usr/share/assimp/models/OBJ";
    if (!fs::is_directory(models)) {
        WARN("skipping: " << models.string() << " is absent (Debian package assimp-testmodels)");
        return;
    }
    const fs::path dir = scratch_dir("mesh_test_assimp");
    std::size_t loaded = 0, rejected = 0;
    for (const auto& entry : fs::recursive_directory_iterator(models)) {
        std::string extension = entry.path().extension().string();
        for (char& ch : extension) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
        if (!entry.is_regular_file() || extension != ".obj") continue;
        const std::string file = entry.path().string();
        INFO(file);
        try {
            const rt::Scene s = load_mesh_scene(dir, file);
            CHECK(s.triangles.size() > 0);
            ++loaded;
            if (entry.path().filename() == "box.obj") CHECK(s.triangles.size() == 12);
        } catch (const rt::Error& e) {
            // Anything but rt::Error escapes and fails the test case.
            CHECK(e.exit_code() == 2);
            CHECK(std::string(e.what()).rfind(prefix(dir, file), 0) == 0);
            ++rejected;
        }
    }
    CAPTURE(loaded, rejected);
    CHECK(loaded > 0);
}

TEST_CASE("the bunny scenes load the Stanford bunny's 3674 triangles", "[mesh]") {
    for (const char* name : {"bunny_glass.json", "bunny_mirror.json"}) {
        INFO(name);
        const rt::Scene s = rt::load_scene_file(std::string(RT_SOURCE_DIR) + "/scenes/bench/" + name);
        CHECK(s.triangles.size() == 3674 + 2);  // the bunny and a floor of two
        CHECK(s.degenerate_triangles_skipped == 0);
        // Scale 0.2 puts the bunny's feet just above the floor at y = 0 and its ears at about 1.93.
        float min_y = 1e30f, max_y = -1e30f;
        for (std::size_t i = 2; i < s.triangles.size(); ++i) {
            for (float y : {s.triangles.ay[i], s.triangles.by[i], s.triangles.cy[i]}) {
                min_y = std::min(min_y, y);
                max_y = std::max(max_y, y);
            }
        }
        CHECK(min_y > 0.f);
        CHECK(max_y == Approx(1.932).margin(0.01));
    }
}
