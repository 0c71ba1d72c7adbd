// Scene loading: every field read back, defaults, comments, and one test per class of bad input (docs/scene-format.md).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "scene/describe.h"
#include "scene/load.h"
#include "scene/name_suggestions.h"
#include "test_util.h"

namespace {

using rt::test::scene_error;

/// A valid scene, one setting per line so that a test can swap one line for a bad one and
/// count the column of the offending value by hand. Line numbers are in the comments.
const std::vector<std::string> base_lines = {
    R"({)",                                                                       // 1
    R"(  "camera": {)",                                                           // 2
    R"(    "eye": [0, 1, 6],)",                                                   // 3
    R"(    "look_at": [0, 0, 0],)",                                               // 4
    R"(    "up": [0, 1, 0],)",                                                    // 5
    R"(    "fov_y": 45,)",                                                        // 6
    R"(    "width": 80,)",                                                        // 7
    R"(    "height": 60)",                                                        // 8
    R"(  },)",                                                                    // 9
    R"(  "render": {)",                                                           // 10
    R"(    "samples": 4,)",                                                       // 11
    R"(    "sampler": "jittered",)",                                              // 12
    R"(    "max_depth": 5,)",                                                     // 13
    R"(    "background": [0.1, 0.2, 0.3],)",                                      // 14
    R"(    "ambient": [0.1, 0.1, 0.1],)",                                         // 15
    R"(    "shading": "blinn-phong")",                                            // 16
    R"(  },)",                                                                    // 17
    R"(  "materials": {)",                                                        // 18
    R"(    "red": {"type": "phong", "ka": [0.1, 0, 0], "kd": [0.7, 0.1, 0.1], "ks": [0.5, 0.5, 0.5], "shininess": 64},)",  // 19
    R"(    "glass": {"type": "dielectric", "ior": 1.5, "fresnel": "schlick"})",  // 20
    R"(  },)",                                                                    // 21
    R"(  "lights": [)",                                                           // 22
    R"(    {"type": "point", "position": [5, 5, 5], "intensity": [1, 1, 1]})",   // 23
    R"(  ],)",                                                                    // 24
    R"(  "objects": [)",                                                          // 25
    R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "red"})",  // 26
    R"(  ])",                                                                     // 27
    R"(})",                                                                       // 28
};

/// The base scene with line `number` (1-based) replaced by each `text`.
std::string scene_with(std::initializer_list<std::pair<int, std::string>> replacements) {
    std::vector<std::string> lines = base_lines;
    for (const auto& [number, text] : replacements) lines.at(static_cast<std::size_t>(number - 1)) = text;
    std::string out;
    for (const std::string& line : lines) out += line + "\n";
    return out;
}

std::string scene_with(int number, const std::string& text) { return scene_with({{number, text}}); }

void check_float3(const rt::Float3& v, float x, float y, float z) {
    CHECK(v.x == x);
    CHECK(v.y == y);
    CHECK(v.z == z);
}

}  // namespace

TEST_CASE("the base scene of these tests is valid", "[scene]") {
    const rt::Scene s = rt::parse_scene(scene_with({}), "t.json");
    CHECK(s.spheres.size() == 1);
    CHECK(s.materials.size() == 2);
}

TEST_CASE("a valid scene round-trips every field", "[scene]") {
    const std::string text = R"({
  "camera": { "eye": [1, 2, 3], "look_at": [0, 0.5, -1], "up": [0, 1, 0.25], "fov_y": 60.5,
              "width": 320, "height": 200 },
  "render": { "samples": 9, "sampler": "jittered", "max_depth": 3, "background": [0.25, 0.5, 0.75],
              "ambient": [0.125, 0.0625, 0.5], "shading": "flat", "shadows": false, "tonemap": "srgb",
              "seed": 4294967295, "min_weight": 0.01 },
  "materials": {
    "zinc":   { "type": "phong", "ka": [0.1, 0.2, 0.3], "kd": [0.4, 0.5, 0.6], "ks": [0.7, 0.8, 0.9],
                "shininess": 32, "km": [0.05, 0.1, 0.15] },
    "apple":  { "type": "mirror", "km": [0.9, 0.8, 0.7] },
    "glass":  { "type": "dielectric", "ior": 1.5, "fresnel": "schlick", "attenuation": [0.2, 0.05, 0] },
    "tinted": { "type": "dielectric", "ior": 1.25, "fresnel": "constant", "reflectance": 0.3 }
  },
  "lights": [ { "type": "point", "position": [5, -5, 2.5], "intensity": [1, 0.5, 0.25] },
              { "type": "directional", "direction": [0, 0, -2], "intensity": [0.3, 0.2, 0.1] } ],
  "objects": [
    { "type": "sphere", "center": [0.5, -1, 2], "radius": 0.75, "material": "glass" },
    { "type": "triangle", "vertices": [[0, 0, 0], [1, 1, 0], [0, 2, 3]], "material": "apple" },
    { "type": "sphere", "center": [-3, 4, -5], "radius": 2, "material": "tinted" },
    { "type": "triangle", "vertices": [[1, 2, 3], [4, 6, 3], [1, 2, 8]], "material": "zinc" }
  ]
})";
    const rt::Scene s = rt::parse_scene(text, "dir/full.json");
    CHECK(s.path == "dir/full.json");

    check_float3(s.camera.eye, 1.f, 2.f, 3.f);
    check_float3(s.camera.look_at, 0.f, 0.5f, -1.f);
    check_float3(s.camera.up, 0.f, 1.f, 0.25f);
    CHECK(s.camera.fov_y == 60.5f);
    CHECK(s.camera.width == 320);
    CHECK(s.camera.height == 200);

    CHECK(s.render.samples == 9);
    CHECK(s.render.sampler == rt::Sampler::jittered);
    CHECK(s.render.max_depth == 3);
    check_float3(s.render.background, 0.25f, 0.5f, 0.75f);
    check_float3(s.render.ambient, 0.125f, 0.0625f, 0.5f);
    CHECK(s.render.shading == rt::Shading::flat);
    CHECK_FALSE(s.render.shadows);
    CHECK(s.render.tonemap == rt::Tonemap::srgb);
    CHECK(s.render.seed == 4294967295u);
    CHECK(s.render.min_weight == 0.01f);

    // Materials keep the file's order (not sorted by name).
    REQUIRE(s.materials.size() == 4);
    const rt::Material& zinc = s.materials[0];
    CHECK(zinc.name == "zinc");
    CHECK(zinc.type == rt::MaterialType::phong);
    check_float3(zinc.ka, 0.1f, 0.2f, 0.3f);
    check_float3(zinc.kd, 0.4f, 0.5f, 0.6f);
    check_float3(zinc.ks, 0.7f, 0.8f, 0.9f);
    CHECK(zinc.shininess == 32.f);
    check_float3(zinc.km, 0.05f, 0.1f, 0.15f);
    const rt::Material& apple = s.materials[1];
    CHECK(apple.name == "apple");
    CHECK(apple.type == rt::MaterialType::mirror);
    check_float3(apple.km, 0.9f, 0.8f, 0.7f);
    const rt::Material& glass = s.materials[2];
    CHECK(glass.name == "glass");
    CHECK(glass.type == rt::MaterialType::dielectric);
    CHECK(glass.ior == 1.5f);
    CHECK(glass.fresnel == rt::Fresnel::schlick);
    check_float3(glass.attenuation, 0.2f, 0.05f, 0.f);
    const rt::Material& tinted = s.materials[3];
    CHECK(tinted.name == "tinted");
    CHECK(tinted.type == rt::MaterialType::dielectric);
    CHECK(tinted.ior == 1.25f);
    CHECK(tinted.fresnel == rt::Fresnel::constant);
    CHECK(tinted.reflectance == 0.3f);
    check_float3(tinted.attenuation, 0.f, 0.f, 0.f);

    REQUIRE(s.lights.size() == 2);
    CHECK(s.lights[0].type == rt::LightType::point);
    check_float3(s.lights[0].position, 5.f, -5.f, 2.5f);
    check_float3(s.lights[0].intensity, 1.f, 0.5f, 0.25f);
    CHECK(s.lights[1].type == rt::LightType::directional);
    check_float3(s.lights[1].direction, 0.f, 0.f, -1.f);  // normalized on load
    check_float3(s.lights[1].intensity, 0.3f, 0.2f, 0.1f);

    REQUIRE(s.spheres.size() == 2);
    CHECK(s.spheres.cx[0] == 0.5f);
    CHECK(s.spheres.cy[0] == -1.f);
    CHECK(s.spheres.cz[0] == 2.f);
    CHECK(s.spheres.radius[0] == 0.75f);
    CHECK(s.spheres.material[0] == 2);  // glass
    CHECK(s.spheres.cx[1] == -3.f);
    CHECK(s.spheres.cy[1] == 4.f);
    CHECK(s.spheres.cz[1] == -5.f);
    CHECK(s.spheres.radius[1] == 2.f);
    CHECK(s.spheres.material[1] == 3);  // tinted
    CHECK(s.spheres.radius2 == std::vector<float>{0.5625f, 4.f});  // 0.75^2 and 2^2, exact

    REQUIRE(s.triangles.size() == 2);
    const rt::Triangles& t = s.triangles;
    CHECK(t.ax[0] == 0.f);
    CHECK(t.ay[0] == 0.f);
    CHECK(t.az[0] == 0.f);
    CHECK(t.bx[0] == 1.f);
    CHECK(t.by[0] == 1.f);
    CHECK(t.bz[0] == 0.f);
    CHECK(t.cx[0] == 0.f);
    CHECK(t.cy[0] == 2.f);
    CHECK(t.cz[0] == 3.f);
    CHECK(t.material[0] == 1);  // apple
    // (b-a) x (c-a) = (1,1,0) x (0,2,3) = (3,-3,2), length sqrt(22): each component divided by
    // the length, which differs in the last bit from multiplying by its reciprocal.
    const float length = std::sqrt(22.f);
    CHECK(t.nx[0] == 3.f / length);
    CHECK(t.ny[0] == -3.f / length);
    CHECK(t.nz[0] == 2.f / length);
    CHECK(t.nx[0] != 3.f * (1.f / length));
    // (3,4,0) x (0,0,5) = (20,-15,0), length 25.
    CHECK(t.ax[1] == 1.f);
    CHECK(t.ay[1] == 2.f);
    CHECK(t.az[1] == 3.f);
    CHECK(t.bx[1] == 4.f);
    CHECK(t.by[1] == 6.f);
    CHECK(t.bz[1] == 3.f);
    CHECK(t.cx[1] == 1.f);
    CHECK(t.cy[1] == 2.f);
    CHECK(t.cz[1] == 8.f);
    CHECK(t.nx[1] == 0.8f);
    CHECK(t.ny[1] == -0.6f);
    CHECK(t.nz[1] == 0.f);
    CHECK(t.material[1] == 0);  // zinc
    CHECK(s.degenerate_triangles_skipped == 0);
}

TEST_CASE("optional keys take their documented defaults", "[scene]") {
    // No lights, no render.shadows/tonemap/seed/min_weight, no phong km, no attenuation.
    const rt::Scene s = rt::parse_scene(scene_with({{22, ""}, {23, ""}, {24, ""}}), "t.json");
    CHECK(s.lights.empty());
    CHECK(s.render.shadows);
    CHECK(s.render.tonemap == rt::Tonemap::clamp);
    CHECK(s.render.seed == 0u);
    CHECK(s.render.min_weight == 1.f / 1024.f);
    REQUIRE(s.materials.size() == 2);
    check_float3(s.materials[0].km, 0.f, 0.f, 0.f);
    CHECK(s.materials[1].fresnel == rt::Fresnel::schlick);
    check_float3(s.materials[1].attenuation, 0.f, 0.f, 0.f);
    CHECK(s.materials[1].reflectance == 0.f);
}

TEST_CASE("line and block comments are accepted anywhere whitespace is", "[scene]") {
    const std::string text = scene_with({
        {1, R"(// A scene { with "quotes" and braces } in a comment)"},
        {2, R"(  "camera" /* before the colon */ : {  // trailing)"},
        {6, R"(    "fov_y": /* 30 */ 45,)"},
        {27, R"(  ] /* multi)"},
        {28, "line */ }\n// the end, no newline after this"},
    });
    // "{" was line 1: put it back before the comment, and end the text inside the last comment.
    REQUIRE(text.back() == '\n');
    const rt::Scene s = rt::parse_scene(std::string("{").append(text, 0, text.size() - 1), "t.json");
    CHECK(s.camera.fov_y == 45.f);
    CHECK(s.spheres.size() == 1);
}

TEST_CASE("the showcase scene and a scene file on disk load", "[scene]") {
    const rt::Scene s = rt::load_scene_file(std::string(RT_SOURCE_DIR) + "/scenes/showcase.json");
    CHECK(s.spheres.size() == 6);
    CHECK(s.triangles.size() == 3);
    CHECK(s.materials.size() == 7);
    CHECK(s.lights.size() == 2);

    const std::filesystem::path folder = std::filesystem::path(RT_TEST_TMP) / "scene_load_test";
    std::filesystem::create_directories(folder);
    const std::string path = (folder / "bad.json").string();
    std::ofstream(path) << scene_with(6, R"(    "fov_y": 0,)");
    REQUIRE_THROWS_WITH(rt::load_scene_file(path), path + ":6:14: camera.fov_y must be in (0, 180) degrees, got 0");
}

TEST_CASE("an unreadable file names the file and the system's reason", "[scene]") {
    const std::string missing = std::string(RT_TEST_TMP) + "/no/such/scene.json";
    REQUIRE_THROWS_WITH(rt::load_scene_file(missing), missing + ": cannot read scene file: No such file or directory");
    const std::string folder = std::string(RT_SOURCE_DIR) + "/scenes";
    REQUIRE_THROWS_WITH(rt::load_scene_file(folder), folder + ": cannot read scene file: Is a directory");
}

TEST_CASE("an empty file, or one that is not an object, is a clear error", "[scene]") {
    CHECK(scene_error("") == "t.json:1:1: scene file is empty; expected a JSON object");
    CHECK(scene_error("  // only a comment\n/* and another */\n") == "t.json:1:1: scene file is empty; expected a JSON object");
    CHECK(scene_error("\n  [1, 2]") == "t.json:2:3: the scene must be a JSON object, got array of 2 elements");
    CHECK(scene_error("42") == "t.json:1:1: the scene must be a JSON object, got 42");
}

TEST_CASE("malformed JSON reports where the parser stopped and what it expected", "[scene]") {
    // A trailing comma: the parser stops at the "}" on line 9, column 3, wanting a key.
    CHECK(scene_error(scene_with(8, R"(    "height": 60,)")) ==
          "t.json:9:3: invalid JSON: syntax error while parsing object key - unexpected '}'; expected string literal");
    // A missing colon: the number is unexpected, at line 6 column 13.
    CHECK(scene_error(scene_with(6, R"(    "fov_y" 45,)")) ==
          "t.json:6:13: invalid JSON: syntax error while parsing object separator - unexpected number literal; expected ':'");
    // An unterminated string runs to the end of the text.
    CHECK(scene_error("{\n  \"camera\": \"abc") ==
          "t.json:2:17: invalid JSON: syntax error while parsing value - invalid string: missing closing quote; last read: '\"abc'");
    // An object where an array was opened: the ":" after "red" on line 19 is unexpected.
    CHECK(scene_error(scene_with(18, R"(  "materials": [)")) ==
          "t.json:19:10: invalid JSON: syntax error while parsing array - unexpected ':'; expected ']'");
    // A misspelt literal: the lexer fails at the "," after "tru", column 38.
    CHECK_THAT(scene_error(scene_with(16, R"(    "shading": "flat", "shadows": tru,)")),
               Catch::StartsWith("t.json:16:38: invalid JSON: syntax error while parsing value - invalid literal;"));
    // Text after the scene object.
    CHECK_THAT(scene_error(scene_with(28, "} }")),
               Catch::StartsWith("t.json:28:3: invalid JSON: syntax error while parsing value - unexpected '}'; expected end of input"));
    // A number no double holds: at its first digit.
    CHECK(scene_error(scene_with(6, R"(    "fov_y": 1e400,)")) ==
          "t.json:6:14: number 1e400 is out of range; numbers must be finite as 32-bit floats");
}

TEST_CASE("columns count UTF-8 characters, not bytes", "[scene]") {
    // "é" is two bytes but one column: the value 0 starts at column 46 (it would be byte 47).
    CHECK(scene_error(scene_with(20, "    \"verre \xC3\xA9\": {\"type\": \"dielectric\", \"ior\": 0, \"fresnel\": \"schlick\"}")) ==
          "t.json:20:46: materials[\"verre \xC3\xA9\"].ior must be > 0, got 0");
}

TEST_CASE("a repeated key is an error at its second occurrence", "[scene]") {
    CHECK(scene_error(scene_with(7, R"(    "width": 80, "width": 90,)")) == "t.json:7:18: camera.width: duplicate key \"width\"");
}

TEST_CASE("unknown keys are errors at the key, with the nearest valid key", "[scene]") {
    CHECK(scene_error(scene_with(11, R"(    "sampels": 4,)")) == "t.json:11:5: render.sampels: unknown key; did you mean \"samples\"?");
    CHECK(scene_error(scene_with(25, R"(  "objcts": [)")) == "t.json:25:3: objcts: unknown key; did you mean \"objects\"?");
    CHECK(scene_error(scene_with(6, R"(    "fov": 45,)")) == "t.json:6:5: camera.fov: unknown key; did you mean \"fov_y\"?");
    CHECK(scene_error(scene_with(19, R"(    "red": {"type": "phong", "ka": [0, 0, 0], "kd": [0, 0, 0], "ks": [0, 0, 0], "shinyness": 8},)")) ==
          "t.json:19:81: materials.red.shinyness: unknown key; did you mean \"shininess\"?");
    CHECK(scene_error(scene_with(23, R"(    {"type": "point", "positon": [5, 5, 5], "intensity": [1, 1, 1]})")) ==
          "t.json:23:23: lights[0].positon: unknown key; did you mean \"position\"?");
    CHECK(scene_error(scene_with(26, R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "Material": "red"})")) ==
          "t.json:26:58: objects[0].Material: unknown key; did you mean \"material\"?");
    // Keys of another type of object are unknown for this one.
    CHECK(scene_error(scene_with(26, R"(    {"type": "sphere", "vertices": [], "radius": 1, "material": "red"})")) ==
          "t.json:26:24: objects[0].vertices: unknown key; valid keys are \"type\", \"center\", \"radius\", \"material\"");
    // Nothing close: list what is valid.
    CHECK(scene_error(scene_with(13, R"(    "colour": 5,)")) ==
          "t.json:13:5: render.colour: unknown key; valid keys are \"samples\", \"sampler\", \"max_depth\", \"background\", "
          "\"ambient\", \"shading\", \"shadows\", \"tonemap\", \"seed\", \"min_weight\", \"max_rays_per_sample\"");
}

TEST_CASE("missing required keys are errors at the enclosing object", "[scene]") {
    CHECK(scene_error(scene_with(6, "")) == "t.json:2:13: camera.fov_y: missing required key");
    CHECK(scene_error(scene_with({{10, R"(  "rendering": {)"}})) == "t.json:10:3: rendering: unknown key; did you mean \"render\"?");
    CHECK(scene_error(scene_with({{2, R"(  "camera": {},)"}, {3, ""}, {4, ""}, {5, ""}, {6, ""}, {7, ""}, {8, ""}, {9, ""}})) ==
          "t.json:2:13: camera.eye: missing required key");
    CHECK(scene_error("{\n  \"camera\": {}\n}") == "t.json:1:1: render: missing required key");
    CHECK(scene_error("{ \"lights\": [] }") == "t.json:1:1: camera: missing required key");
    CHECK(scene_error(scene_with(26, R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1})")) ==
          "t.json:26:5: objects[0].material: missing required key");
    CHECK(scene_error(scene_with(26, R"(    {"center": [0, 0, 0], "radius": 1, "material": "red"})")) ==
          "t.json:26:5: objects[0].type: missing required key");
    CHECK(scene_error(scene_with(20, R"(    "glass": {"type": "dielectric", "fresnel": "schlick"})")) ==
          "t.json:20:14: materials.glass.ior: missing required key");
    CHECK(scene_error(scene_with(23, R"(    {"type": "directional", "intensity": [1, 1, 1]})")) ==
          "t.json:23:5: lights[0].direction: missing required key");
}

TEST_CASE("values of the wrong type name what was expected and what was found", "[scene]") {
    CHECK(scene_error(scene_with(6, R"(    "fov_y": "45",)")) == "t.json:6:14: camera.fov_y must be a number, got string \"45\"");
    CHECK(scene_error(scene_with(7, R"(    "width": 80.5,)")) == "t.json:7:14: camera.width must be an integer, got 80.5");
    CHECK(scene_error(scene_with(7, R"(    "width": true,)")) == "t.json:7:14: camera.width must be an integer, got boolean true");
    CHECK(scene_error(scene_with(3, R"(    "eye": [0, 1],)")) == "t.json:3:12: camera.eye must be an array of 3 numbers, got array of 2 elements");
    CHECK(scene_error(scene_with(3, R"(    "eye": [0, null, 6],)")) == "t.json:3:16: camera.eye[1] must be a number, got null");
    CHECK(scene_error(scene_with(16, R"(    "shading": "blinn-phong", "shadows": "yes")")) ==
          "t.json:16:42: render.shadows must be true or false, got string \"yes\"");
    CHECK(scene_error(scene_with({{2, R"(  "camera": 5,)"}, {3, ""}, {4, ""}, {5, ""}, {6, ""}, {7, ""}, {8, ""}, {9, ""}})) ==
          "t.json:2:13: camera must be an object, got 5");
    CHECK(scene_error(scene_with({{18, R"(  "materials": 5,)"}, {19, ""}, {20, ""}, {21, ""}})) ==
          "t.json:18:16: materials must be an object, got 5");
    CHECK(scene_error(scene_with({{25, R"(  "objects": 7)"}, {26, ""}, {27, ""}})) == "t.json:25:14: objects must be an array, got 7");
    CHECK(scene_error(scene_with({{22, R"(  "lights": {},)"}, {23, ""}, {24, ""}})) == "t.json:22:13: lights must be an array, got object");
    CHECK(scene_error(scene_with(26, R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": 0})")) ==
          "t.json:26:70: objects[0].material must be a string, got 0");
    CHECK(scene_error(scene_with(26, R"(    {"type": "triangle", "vertices": [[0, 0, 0], [1, 0, 0]], "material": "red"})")) ==
          "t.json:26:38: objects[0].vertices must be an array of 3 points, got array of 2 elements");
    CHECK(scene_error(scene_with(26, R"(    {"type": "triangle", "vertices": [[0, 0, 0], [1, 0, 0], 5], "material": "red"})")) ==
          "t.json:26:61: objects[0].vertices[2] must be an array of 3 numbers, got 5");
}

TEST_CASE("numbers must be finite as 32-bit floats", "[scene]") {
    CHECK(scene_error(scene_with(26, R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1e39, "material": "red"})")) ==
          "t.json:26:55: objects[0].radius must be finite as a 32-bit float, got 1e+39");
    CHECK(scene_error(scene_with(3, R"(    "eye": [0, -3.5e38, 6],)")) ==
          "t.json:3:16: camera.eye[1] must be finite as a 32-bit float, got -3.5e+38");
    // FLT_MAX itself is fine.
    CHECK_NOTHROW(rt::parse_scene(scene_with(23, R"(    {"type": "point", "position": [3.4028234e38, 5, 5], "intensity": [1, 1, 1]})"), "t.json"));
}

TEST_CASE("camera values outside their ranges are errors", "[scene]") {
    CHECK(scene_error(scene_with(6, R"(    "fov_y": 180,)")) == "t.json:6:14: camera.fov_y must be in (0, 180) degrees, got 180");
    CHECK(scene_error(scene_with(6, R"(    "fov_y": -5,)")) == "t.json:6:14: camera.fov_y must be in (0, 180) degrees, got -5");
    CHECK(scene_error(scene_with(7, R"(    "width": 0,)")) == "t.json:7:14: camera.width must be an integer in 1..65536, got 0");
    CHECK(scene_error(scene_with(8, R"(    "height": 65537)")) == "t.json:8:15: camera.height must be an integer in 1..65536, got 65537");
    CHECK(scene_error(scene_with({{7, R"(    "width": 65536,)"}, {8, R"(    "height": 4097)"}})) ==
          "t.json:8:15: camera.width x camera.height must be <= 268435456 (2^28), got 65536 x 4097 = 268500992");
    CHECK_NOTHROW(rt::parse_scene(scene_with({{7, R"(    "width": 65536,)"}, {8, R"(    "height": 4096)"}}), "t.json"));
    CHECK_NOTHROW(rt::parse_scene(scene_with(7, R"(    "width": 80.0,)"), "t.json"));  // an integral number is an integer
}

TEST_CASE("a camera without a view direction or with up along it is an error", "[scene]") {
    CHECK(scene_error(scene_with(4, R"(    "look_at": [0, 1, 6],)")) ==
          "t.json:4:16: camera.look_at must differ from camera.eye (the view direction has zero length)");
    CHECK(scene_error(scene_with(5, R"(    "up": [0, 0, 0],)")) == "t.json:5:11: camera.up must not be zero-length");
    // eye (0,1,6) to look_at (0,0,0): up (0,2,12) points the same way backwards.
    CHECK(scene_error(scene_with(5, R"(    "up": [0, 2, 12],)")) ==
          "t.json:5:11: camera.up must not be parallel to the view direction (camera.look_at - camera.eye)");
    CHECK(scene_error(scene_with(5, R"(    "up": [0, -1, -6],)")) ==
          "t.json:5:11: camera.up must not be parallel to the view direction (camera.look_at - camera.eye)");
    CHECK(scene_error(scene_with(3, R"(    "eye": [0, 1, 3.4028234e38],)")) ==
          "t.json:4:16: camera.look_at - camera.eye cannot be normalized in 32-bit floats (too long or too short)");
}

TEST_CASE("render values outside their ranges are errors", "[scene]") {
    CHECK(scene_error(scene_with(11, R"(    "samples": 0,)")) == "t.json:11:16: render.samples must be an integer in 1..1048576, got 0");
    CHECK(scene_error(scene_with(11, R"(    "samples": 2.5,)")) == "t.json:11:16: render.samples must be an integer, got 2.5");
    CHECK(scene_error(scene_with(11, R"(    "samples": 8,)")) ==
          "t.json:11:16: render.samples must be a perfect square (n x n strata) for sampler \"jittered\", got 8");
    CHECK_NOTHROW(rt::parse_scene(scene_with({{11, R"(    "samples": 8,)"}, {12, R"(    "sampler": "random",)"}}), "t.json"));
    CHECK_NOTHROW(rt::parse_scene(scene_with(11, R"(    "samples": 1,)"), "t.json"));
    CHECK(scene_error(scene_with(13, R"(    "max_depth": -1,)")) == "t.json:13:18: render.max_depth must be an integer in 0..1000, got -1");
    CHECK(scene_error(scene_with(13, R"(    "max_depth": 3000000000,)")) == "t.json:13:18: render.max_depth must be an integer in 0..1000, got 3000000000");
    CHECK(scene_error(scene_with(13, R"(    "max_depth": 1001,)")) == "t.json:13:18: render.max_depth must be an integer in 0..1000, got 1001");
    CHECK(scene_error(scene_with(14, R"(    "background": [0.1, -0.2, 0.3],)")) == "t.json:14:25: render.background[1] must be >= 0, got -0.2");
    CHECK(scene_error(scene_with(15, R"(    "ambient": [0.1, 0.1],)")) == "t.json:15:16: render.ambient must be an array of 3 numbers, got array of 2 elements");
    CHECK(scene_error(scene_with(16, R"(    "shading": "blinn-phong", "seed": -1)")) ==
          "t.json:16:39: render.seed must be an integer in 0..4294967295, got -1");
    CHECK(scene_error(scene_with(16, R"(    "shading": "blinn-phong", "seed": 4294967296)")) ==
          "t.json:16:39: render.seed must be an integer in 0..4294967295, got 4294967296");
    CHECK(scene_error(scene_with(16, R"(    "shading": "blinn-phong", "min_weight": -0.5)")) ==
          "t.json:16:45: render.min_weight must be >= 0, got -0.5");
}

TEST_CASE("material, light and object values outside their ranges are errors", "[scene]") {
    CHECK(scene_error(scene_with(19, R"(    "red": {"type": "phong", "ka": [0, 0, 0], "kd": [0, -1, 0], "ks": [0, 0, 0], "shininess": 8},)")) ==
          "t.json:19:57: materials.red.kd[1] must be >= 0, got -1");
    CHECK(scene_error(scene_with(19, R"(    "red": {"type": "phong", "ka": [0, 0, 0], "kd": [0, 0, 0], "ks": [0, 0, 0], "shininess": -8},)")) ==
          "t.json:19:94: materials.red.shininess must be >= 0, got -8");
    CHECK(scene_error(scene_with(19, R"(    "red": {"type": "mirror", "km": [0.5, 0.5, -0.5]},)")) ==
          "t.json:19:48: materials.red.km[2] must be >= 0, got -0.5");
    CHECK(scene_error(scene_with(20, R"(    "glass": {"type": "dielectric", "ior": 0, "fresnel": "schlick"})")) ==
          "t.json:20:44: materials.glass.ior must be > 0, got 0");
    CHECK(scene_error(scene_with(20, R"(    "glass": {"type": "dielectric", "ior": 1.5, "fresnel": "schlick", "attenuation": [-1, 0, 0]})")) ==
          "t.json:20:87: materials.glass.attenuation[0] must be >= 0, got -1");
    CHECK(scene_error(scene_with(23, R"(    {"type": "point", "position": [5, 5, 5], "intensity": [1, 1, -1]})")) ==
          "t.json:23:66: lights[0].intensity[2] must be >= 0, got -1");
    CHECK(scene_error(scene_with(26, R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 0, "material": "red"})")) ==
          "t.json:26:55: objects[0].radius must be > 0, got 0");
    CHECK(scene_error(scene_with(26, R"(    {"type": "sphere", "center": [0, 0, 0], "radius": -1, "material": "red"})")) ==
          "t.json:26:55: objects[0].radius must be > 0, got -1");
}

TEST_CASE("a directional light needs a direction, which is normalized", "[scene]") {
    CHECK(scene_error(scene_with(23, R"(    {"type": "directional", "direction": [0, 0, 0], "intensity": [1, 1, 1]})")) ==
          "t.json:23:42: lights[0].direction must not be zero-length");
    const rt::Scene s = rt::parse_scene(scene_with(23, R"(    {"type": "directional", "direction": [3, 0, -4], "intensity": [1, 1, 1]})"), "t.json");
    REQUIRE(s.lights.size() == 1);
    check_float3(s.lights[0].direction, 0.6f, 0.f, -0.8f);
}

TEST_CASE("enumerated strings must be one of their values, with a suggestion", "[scene]") {
    CHECK(scene_error(scene_with(12, R"(    "sampler": "jitterd",)")) ==
          "t.json:12:16: render.sampler must be one of \"center\", \"jittered\", \"random\", got \"jitterd\"; did you mean \"jittered\"?");
    CHECK(scene_error(scene_with(16, R"(    "shading": "phong")")) ==
          "t.json:16:16: render.shading must be one of \"blinn-phong\", \"flat\", got \"phong\"");
    CHECK(scene_error(scene_with(16, R"(    "shading": "flat", "tonemap": "sRGB")")) ==
          "t.json:16:35: render.tonemap must be one of \"clamp\", \"srgb\", got \"sRGB\"; did you mean \"srgb\"?");
    CHECK(scene_error(scene_with(20, R"(    "glass": {"type": "dielectric", "ior": 1.5, "fresnel": "shlick"})")) ==
          "t.json:20:60: materials.glass.fresnel must be one of \"schlick\", \"constant\", got \"shlick\"; did you mean \"schlick\"?");
    CHECK(scene_error(scene_with(20, R"(    "glass": {"type": "glass", "ior": 1.5})")) ==
          "t.json:20:23: materials.glass.type must be one of \"phong\", \"mirror\", \"dielectric\", got \"glass\"");
    CHECK(scene_error(scene_with(23, R"(    {"type": "sun", "position": [5, 5, 5], "intensity": [1, 1, 1]})")) ==
          "t.json:23:14: lights[0].type must be one of \"point\", \"directional\", \"area\", \"spot\", got \"sun\"");
    CHECK(scene_error(scene_with(26, R"(    {"type": "spehre", "center": [0, 0, 0], "radius": 1, "material": "red"})")) ==
          "t.json:26:14: objects[0].type must be one of \"sphere\", \"triangle\", \"mesh\", \"plane\", got \"spehre\"; did you mean \"sphere\"?");
    CHECK(scene_error(scene_with(12, R"(    "sampler": 3,)")) ==
          "t.json:12:16: render.sampler must be one of \"center\", \"jittered\", \"random\", got 3");
}

TEST_CASE("reflectance is required exactly when fresnel is constant, and lies between 0 and 1", "[scene]") {
    CHECK(scene_error(scene_with(20, R"(    "glass": {"type": "dielectric", "ior": 1.5, "fresnel": "constant"})")) ==
          "t.json:20:14: materials.glass.reflectance: missing required key (fresnel is \"constant\")");
    CHECK(scene_error(scene_with(20, R"(    "glass": {"type": "dielectric", "ior": 1.5, "fresnel": "schlick", "reflectance": 0.5})")) ==
          "t.json:20:71: materials.glass.reflectance: only allowed when fresnel is \"constant\"");
    CHECK(scene_error(scene_with(20, R"(    "glass": {"type": "dielectric", "ior": 1.5, "fresnel": "constant", "reflectance": 1.5})")) ==
          "t.json:20:87: materials.glass.reflectance must be in [0, 1], got 1.5");
    CHECK(scene_error(scene_with(20, R"(    "glass": {"type": "dielectric", "ior": 1.5, "fresnel": "constant", "reflectance": -0.1})")) ==
          "t.json:20:87: materials.glass.reflectance must be in [0, 1], got -0.1");
    const rt::Scene s = rt::parse_scene(
        scene_with(20, R"(    "glass": {"type": "dielectric", "ior": 1.5, "fresnel": "constant", "reflectance": 1})"), "t.json");
    CHECK(s.materials[1].reflectance == 1.f);
}

TEST_CASE("an undefined material is an error naming it and the nearest defined one", "[scene]") {
    CHECK(scene_error(scene_with(26, R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "rde"})")) ==
          "t.json:26:70: objects[0].material: undefined material \"rde\"; did you mean \"red\"?");
    CHECK(scene_error(scene_with(26, R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "steel"})")) ==
          "t.json:26:70: objects[0].material: undefined material \"steel\"; defined materials are \"red\", \"glass\"");
    CHECK(scene_error(scene_with({{18, R"(  "materials": {},)"}, {19, ""}, {20, ""}, {21, ""}})) ==
          "t.json:26:70: objects[0].material: undefined material \"red\"; no materials are defined");
}

TEST_CASE("a degenerate triangle written in the scene is an error", "[scene]") {
    CHECK(scene_error(scene_with(26, R"(    {"type": "triangle", "vertices": [[0, 0, 0], [1, 1, 1], [2, 2, 2]], "material": "red"})")) ==
          "t.json:26:38: objects[0].vertices form a degenerate triangle (zero area: the vertices are collinear or coincide)");
    CHECK(scene_error(scene_with(26, R"(    {"type": "triangle", "vertices": [[1, 2, 3], [1, 2, 3], [0, 0, 1]], "material": "red"})")) ==
          "t.json:26:38: objects[0].vertices form a degenerate triangle (zero area: the vertices are collinear or coincide)");
    // The cross product's squared length overflows float: no finite unit normal.
    CHECK(scene_error(scene_with(26, R"(    {"type": "triangle", "vertices": [[0, 0, 0], [1e20, 0, 0], [0, 1e20, 0]], "material": "red"})")) ==
          "t.json:26:38: objects[0].vertices form a triangle whose normal is not finite in 32-bit floats (coordinates too large)");
}

TEST_CASE("mesh objects are checked: keys, values, and the file", "[scene]") {
    CHECK(scene_error(scene_with(26, R"(    {"type": "mesh", "file": "bunny.obj", "material": "red", "scale": 2, "rotate_y": 90, "translate": [0, 1, 0]})")) ==
          "t.json:26:30: objects[0].file: cannot load mesh \"bunny.obj\": cannot read bunny.obj: No such file or directory");
    CHECK(scene_error(scene_with(26, R"(    {"type": "mesh", "file": "bunny.obj", "material": "red", "scael": 2})")) ==
          "t.json:26:62: objects[0].scael: unknown key; did you mean \"scale\"?");
    CHECK(scene_error(scene_with(26, R"(    {"type": "mesh", "material": "red"})")) == "t.json:26:5: objects[0].file: missing required key");
    CHECK(scene_error(scene_with(26, R"(    {"type": "mesh", "file": "bunny.obj", "material": "red", "scale": 0})")) ==
          "t.json:26:71: objects[0].scale must be > 0, got 0");
    CHECK(scene_error(scene_with(26, R"(    {"type": "mesh", "file": "bunny.obj", "material": "rde"})")) ==
          "t.json:26:55: objects[0].material: undefined material \"rde\"; did you mean \"red\"?");
}

TEST_CASE("describe_scene prints settings, counts, bounds and materials", "[scene]") {
    const rt::Scene s = rt::parse_scene(
        scene_with({{20, R"(    "glass": {"type": "dielectric", "ior": 1.5, "fresnel": "constant", "reflectance": 0.25})"},
                    {26, R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "red"},)"},
                    {27, R"(    {"type": "triangle", "vertices": [[-2, 0, 0], [0, 3, 0], [0, 0, 5]], "material": "glass"}])"}}),
        "t.json");
    const rt::SceneBounds b = rt::scene_bounds(s);
    CHECK_FALSE(b.empty);
    check_float3(b.min, -2.f, -1.f, -1.f);
    check_float3(b.max, 1.f, 3.f, 5.f);

    std::ostringstream out;
    rt::describe_scene(s, out);
    const std::string text = out.str();
    CHECK_THAT(text, Catch::Contains("scene:      t.json\n"));
    CHECK_THAT(text, Catch::Contains("fov_y 45 degrees, 80 x 60 pixels\n"));
    CHECK_THAT(text, Catch::Contains("4 samples per pixel (jittered), max_depth 5, shading blinn-phong, shadows on"));
    CHECK_THAT(text, Catch::Contains("objects:    1 sphere, 1 triangle\n"));
    CHECK_THAT(text, Catch::Contains("materials:  2 (1 phong, 0 mirror, 1 dielectric)\n"));
    CHECK_THAT(text, Catch::Contains("lights:     1 (1 point, 0 directional)\n"));
    CHECK_THAT(text, Catch::Contains("bounds:     min (-2, -1, -1), max (1, 3, 5)\n"));
    CHECK_THAT(text, Catch::Contains("material:   red (phong)"));
    CHECK_THAT(text, Catch::Contains("material:   glass (dielectric) ior 1.5 fresnel constant, reflectance 0.25"));

    rt::Scene empty;
    CHECK(rt::scene_bounds(empty).empty);
}

TEST_CASE("nearest-name suggestions", "[scene]") {
    CHECK(rt::edit_distance("sampels", "samples") == 1);  // a swap counts once
    CHECK(rt::edit_distance("radus", "radius") == 1);
    CHECK(rt::edit_distance("Material", "material") == 0);
    CHECK(rt::edit_distance("", "abc") == 3);
    CHECK(rt::nearest_name("shinyness", {"type", "ka", "kd", "ks", "shininess", "km"}) == "shininess");
    CHECK(rt::nearest_name("kx", {"type", "ka", "kd"}) == "ka");  // the first of equals
    CHECK(rt::nearest_name("colour", {"samples", "sampler", "seed"}).empty());
    CHECK(rt::quote_names({"a", "b\"c"}) == "\"a\", \"b\\\"c\"");
}
