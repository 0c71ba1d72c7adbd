// OBJ meshes as untrusted input: strict numbers and corners, errors at the OBJ line, bounded time, and tinyobjloader's triangles kept.
#include <catch2/catch.hpp>

#include <tiny_obj_loader.h>

#include <algorithm>
#include <chrono>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/input_file.h"
#include "scene/load.h"
#include "scene/obj_parse.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

using rt::test::scratch_dir;

const fs::path data = fs::path(RT_SOURCE_DIR) / "tests" / "data" / "obj";

/// A scene whose only object, on line 6, is a mesh of `file`; its "file" value starts at column 30.
std::string scene_with_mesh(const std::string& file) {
    return R"({
  "camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 45, "width": 8, "height": 8},
  "render": {"samples": 1, "sampler": "center", "max_depth": 1, "background": [0, 0, 0], "ambient": [0, 0, 0], "shading": "flat"},
  "materials": {"m": {"type": "mirror", "km": [1, 1, 1]}},
  "objects": [
    {"type": "mesh", "file": ")" + file + R"(", "material": "m"}
  ]
}
)";
}

/// The scene (at `dir`/scene.json) with one mesh of `file`.
rt::Scene load(const fs::path& dir, const std::string& file) {
    return rt::parse_scene(scene_with_mesh(file), (dir / "scene.json").string());
}

/// The message of the rt::Error that loading `file` throws (exit code 2), or "no error".
std::string error_of(const fs::path& dir, const std::string& file) {
    try {
        (void)load(dir, file);
    } catch (const rt::Error& e) {
        CHECK(e.exit_code() == 2);
        return e.what();
    }
    return "no error";
}

/// What every mesh error starts with: the scene, the file value's line:column and path, the mesh.
std::string prefix(const fs::path& dir, const std::string& file) {
    return (dir / "scene.json").string() + ":6:30: objects[0].file: cannot load mesh \"" + file + "\": ";
}

/// The error of the data file tests/data/obj/`name`, after the prefix ("" if it had none).
std::string data_error(const std::string& name) {
    const fs::path dir = scratch_dir("obj_strict_data");
    const std::string file = (data / name).string();
    const std::string message = error_of(dir, file);
    const std::string start = prefix(dir, file);
    if (message.rfind(start, 0) != 0) return "unexpected: " + message;
    return message.substr(start.size());
}

/// tinyobjloader's reading of `text` (triangulated): positions, and the vertex indices of its
/// triangles in shape order; false when it fails.
bool tinyobj_reference(const std::string& text, std::vector<float>& positions, std::vector<std::uint32_t>& corners) {
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warnings, errors;
    std::istringstream stream(text);
    if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warnings, &errors, &stream, nullptr, true, false)) return false;
    positions = attrib.vertices;
    corners.clear();
    for (const tinyobj::shape_t& shape : shapes)
        for (const tinyobj::index_t& index : shape.mesh.indices) corners.push_back(static_cast<std::uint32_t>(index.vertex_index));
    return true;
}

std::string read_text(const fs::path& path) {
    std::string text, reason;
    REQUIRE(rt::try_read_input_file(path.string(), text, reason));
    return text;
}

/// parse_obj and tinyobjloader agree on `text`: the same float bits, the same triangles in the same order.
void check_same_as_tinyobj(const std::string& text) {
    rt::ObjMesh mesh;
    REQUIRE(rt::parse_obj(text, mesh).empty());
    std::vector<float> positions;
    std::vector<std::uint32_t> corners;
    REQUIRE(tinyobj_reference(text, positions, corners));
    REQUIRE(mesh.positions.size() == positions.size());
    CHECK(std::memcmp(mesh.positions.data(), positions.data(), positions.size() * sizeof(float)) == 0);
    CHECK(mesh.corners == corners);
}

}  // namespace

TEST_CASE("OBJ numbers are strict: non-finite, malformed or trailing garbage is an error at its OBJ line", "[obj]") {
    CHECK(data_error("nan.obj") == "line 3: v: \"nan\" is not a decimal number");
    CHECK(data_error("garbage.obj") == "line 3: v: \"garbage\" is not a decimal number");
    CHECK(data_error("trailing_garbage.obj") == "line 3: v: \"0.5x\" is not a decimal number");
    CHECK(data_error("extra_token.obj") == "line 2: v: \"extra\" is not a decimal number");
    CHECK(data_error("infinity.obj") == "line 4: v: \"inf\" is not a decimal number");
    CHECK(data_error("overflow.obj") == "line 3: v: \"1e400\" is out of range (not finite)");
    CHECK(data_error("two_coordinates.obj") == "line 2: v needs x y z (then w, or r g b), got 2 numbers");
    CHECK(data_error("normal_nan.obj") == "line 4: vn: \"nan\" is not a decimal number");
    CHECK(data_error("texcoord_hex.obj") == "line 4: vt: \"0x5\" is not a decimal number");
}

TEST_CASE("OBJ face corners are strict", "[obj]") {
    const std::string corner_rule = " is not i, i/j, i//k or i/j/k with non-zero integer indices";
    CHECK(data_error("face_word.obj") == "line 4: face corner \"three\"" + corner_rule);
    CHECK(data_error("face_zero.obj") == "line 4: face corner \"0\"" + corner_rule);
    CHECK(data_error("face_four_slashes.obj") == "line 4: face corner \"1/1/1/1\"" + corner_rule);
    rt::ObjMesh mesh;
    for (const char* bad : {"1/", "1/0", "1//0", "//1", "-", "-0", "1/2/", "1///2", "1/+"}) {
        INFO(bad);
        CHECK(rt::parse_obj(std::string("v 0 0 0\nf 1 1 ") + bad + "\n", mesh) ==
              "line 2: face corner \"" + std::string(bad) + "\"" + corner_rule);
    }
    for (const char* good : {"1", "+1", "1/7", "1//7", "1/7/7", "-1", "-1/-1/-1"}) {
        INFO(good);
        CHECK(rt::parse_obj(std::string("v 0 0 0\nf 1 1 ") + good + "\n", mesh).empty());
    }
    std::string big = "v 0 0 0\nf";
    for (std::size_t i = 0; i <= rt::max_face_vertices; ++i) big += " 1";
    CHECK(rt::parse_obj(big + "\n", mesh) == "line 2: a face of more than 65536 vertices");
}

TEST_CASE("OBJ number forms, blanks, comments, ignored commands and all three line ends are read", "[obj]") {
    const fs::path dir = scratch_dir("obj_strict_forms");
    const rt::Scene s = load(dir, (data / "forms.obj").string());
    REQUIRE(s.triangles.size() == 3);
    CHECK(s.degenerate_triangles_skipped == 0);
    CHECK(s.triangles.nz[0] == 1.f);
    CHECK(s.triangles.nz[1] == -1.f);
    CHECK(s.triangles.nz[2] == 1.f);
    CHECK(s.triangles.cx[0] == 1.f);  // 0.1e1
    CHECK(s.triangles.cy[0] == 1.f);  // 0.1E+1
    rt::ObjMesh mesh;
    REQUIRE(rt::parse_obj(read_text(data / "forms.obj"), mesh).empty());
    CHECK(mesh.vertex_count() == 5);
    CHECK(std::signbit(mesh.positions[1]));  // -0. stays negative zero
}

TEST_CASE("a NUL byte is an error at its line, and a huge file of NULs fails at once", "[obj]") {
    CHECK(data_error("nul.obj") == "line 5: a NUL byte: this is not a text OBJ file");
    rt::ObjMesh mesh;
    CHECK(rt::parse_obj(std::string("v 0 0 0 # \0\n", 12), mesh) == "line 1: a NUL byte: this is not a text OBJ file");
    CHECK(rt::parse_obj(std::string("\xfe\xff\0v\0 \0001", 8), mesh) == "line 1: a NUL byte: this is not a text OBJ file");

    // 256 MiB of NULs, one line: the parse stops at the first byte.
    const fs::path dir = scratch_dir("obj_strict_nuls");
    {
        std::ofstream out(dir / "nuls.obj", std::ios::binary);
        const std::string block(std::size_t{1} << 20, '\0');
        for (int i = 0; i < 256; ++i) out << block;
    }
    const std::string text = read_text(dir / "nuls.obj");
    const auto start = std::chrono::steady_clock::now();
    CHECK(rt::parse_obj(text, mesh) == "line 1: a NUL byte: this is not a text OBJ file");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    CHECK(seconds < 0.1);
    CHECK(mesh.positions.capacity() == 0);
    fs::remove_all(dir);
}

TEST_CASE("vertex indices out of range are reported at the first line that has one", "[obj]") {
    rt::ObjMesh mesh;
    // A positive index may point ahead to a later `v` line; one past the last is out of range.
    CHECK(rt::parse_obj("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", mesh).empty());
    CHECK(mesh.triangle_count() == 1);
    CHECK(rt::parse_obj("v 0 0 0\nv 1 0 0\nf 1 2 +0004\nf -1 -2 -3\nv 0 1 0\n", mesh) ==
          "line 3: face vertex index +0004 is out of range (the file has 3 vertices)");
    CHECK(rt::parse_obj("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nf 1 2 4\nv 0 1 0\n", mesh) ==
          "line 3: face vertex index -3 is out of range (the file has 3 vertices)");
    CHECK(rt::parse_obj("v 0 0 0\nf 1 1 99999999999999999999999\n", mesh) ==
          "line 2: face vertex index 99999999999999999999999 is out of range (the file has 1 vertex)");
}

TEST_CASE("polygons become tinyobjloader's triangles: quads by the shorter diagonal, larger ones by its ear clipping", "[obj]") {
    SECTION("the Stanford bunny and the assimp OBJ models") {
        check_same_as_tinyobj(read_text(fs::path(RT_SOURCE_DIR) / "scenes" / "meshes" / "bunny.obj"));
        for (const char* model : {"concave_polygon.obj", "box.obj", "spider.obj", "WusonOBJ.obj", "regr01.obj", "box_longline.obj"}) {
            const fs::path path = fs::path("/usr/share/assimp/models/OBJ") / model;
            if (!fs::exists(path)) continue;  // assimp-testmodels not installed
            INFO(path.string());
            check_same_as_tinyobj(read_text(path));
        }
    }
    SECTION("seeded random polygons of 4 to 12 vertices, convex and concave, in all orientations") {
        std::mt19937 rng(20261217);
        std::uniform_real_distribution<float> radius(0.2f, 1.f), unit(-1.f, 1.f);
        std::string text;
        int faces = 0;
        for (int polygon = 0; polygon < 400; ++polygon) {
            const int n = 4 + polygon % 9;
            // A star-shaped polygon (random radius per corner: often concave) in a random plane.
            float ax = unit(rng), ay = unit(rng), az = unit(rng);
            const float bx = unit(rng), by = unit(rng), bz = unit(rng);
            if (polygon % 3 == 0) ax = 1, ay = 0, az = 0;  // and some in axis planes
            for (int k = 0; k < n; ++k) {
                const float angle = 6.2831853f * static_cast<float>(k) / static_cast<float>(n);
                const float r = polygon % 2 ? 1.f : radius(rng);
                const float u = r * std::cos(angle), v = r * std::sin(angle);
                std::ostringstream line;
                line.precision(9);
                line << "v " << u * ax + v * bx << ' ' << u * ay + v * by << ' ' << u * az + v * bz << '\n';
                text += line.str();
            }
            std::ostringstream face;
            face << 'f';
            for (int k = 0; k < n; ++k) face << ' ' << -(n - k);
            text += face.str() + '\n';
            ++faces;
        }
        CHECK(faces == 400);
        check_same_as_tinyobj(text);
    }
    SECTION("ear clipping has a work bound: a convex 20000-gon is an error, not minutes of work") {
        std::ostringstream obj;
        for (int k = 0; k < 20000; ++k) obj << "v " << std::cos(k * 6.283185307 / 20000) << ' ' << std::sin(k * 6.283185307 / 20000) << " 0\n";
        obj << "# the polygon\nf";
        for (int k = 1; k <= 20000; ++k) obj << ' ' << k;
        rt::ObjMesh mesh;
        const auto start = std::chrono::steady_clock::now();
        CHECK(rt::parse_obj(obj.str() + "\n", mesh) == "line 20002: too many polygon vertices to triangulate in bounded time");
        CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < 30);
    }
    SECTION("a convex 256-gon gives 254 triangles") {
        std::ostringstream obj;
        for (int k = 0; k < 256; ++k) obj << "v " << std::cos(k * 6.283185307 / 256) << ' ' << std::sin(k * 6.283185307 / 256) << " 0\n";
        obj << 'f';
        for (int k = 1; k <= 256; ++k) obj << ' ' << k;
        const std::string text = obj.str();
        rt::ObjMesh mesh;
        REQUIRE(rt::parse_obj(text + "\n", mesh).empty());
        CHECK(mesh.triangle_count() == 254);
        check_same_as_tinyobj(text + "\n");
    }
}

TEST_CASE("every OBJ file of assimp's test models, valid or not, loads or fails with one clear line", "[obj]") {
    const fs::path models = "/usr/share/assimp/models";
    if (!fs::is_directory(models)) {
        WARN("skipping: " << models.string() << " is absent (Debian package assimp-testmodels)");
        return;
    }
    const fs::path dir = scratch_dir("obj_strict_assimp");
    std::size_t loaded = 0, rejected = 0;
    for (const auto& entry : fs::recursive_directory_iterator(models)) {
        std::string extension = entry.path().extension().string();
        for (char& ch : extension) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
        if (!entry.is_regular_file() || extension != ".obj") continue;
        const std::string file = entry.path().string();
        INFO(file);
        try {
            const rt::Scene s = load(dir, file);
            CHECK(s.triangles.size() > 0);
            ++loaded;
        } catch (const rt::Error& e) {
            const std::string message = e.what();
            INFO(message);
            CHECK(e.exit_code() == 2);
            CHECK(message.rfind(prefix(dir, file), 0) == 0);
            CHECK(message.find('\n') == std::string::npos);
            CHECK(message.size() < 300);
            ++rejected;
        }
    }
    CAPTURE(loaded, rejected);
    CHECK(loaded >= 15);
    CHECK(rejected >= 3);  // invalid/empty.obj, invalid/malformed*.obj among them
}
