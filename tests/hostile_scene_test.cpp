// Hostile scene files: whatever the bytes, the loader ends quickly with one located error, never a crash (DESIGN.md, Untrusted input).
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "scene/load.h"
#include "scene/name_suggestions.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

using rt::test::scene_error;

const fs::path data_dir = fs::path(RT_SOURCE_DIR) / "tests" / "data" / "hostile_scene";

std::string bytes_of(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    REQUIRE(f);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

/// The error for data file `name`, parsed under its own name.
std::string error_of(const std::string& name) { return scene_error(bytes_of(data_dir / name), name); }

/// A minimal valid scene whose materials object is `materials` and whose one sphere uses `material`.
std::string scene_with_materials(const std::string& materials, const std::string& material) {
    return R"({"camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 40, "width": 4, "height": 4},
"render": {"samples": 1, "sampler": "center", "max_depth": 1, "background": [0, 0, 0], "ambient": [0, 0, 0], "shading": "flat"},
"materials": {)" + materials + R"(},
"objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": ")" + material + R"("}]})";
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// `raylanes render SCENE -o out.png --quiet` in a fresh folder; also checks that no image was written.
rt::test::CliRun render_cli(const fs::path& scene) {
    // One folder per scene: ctest runs test cases in parallel, and they must not share one.
    const fs::path dir = rt::test::scratch_dir("hostile_scene_cli_" + scene.filename().string());
    const rt::test::CliRun run = rt::test::run_raylanes("render '" + scene.string() + "' -o out.png --quiet", dir);
    CHECK_FALSE(fs::exists(dir / "out.png"));
    return run;
}

/// The CLI fails on data file `name` with exit code 2 and exactly the one line "raylanes: error: PATH:`located`".
void expect_cli_error(const std::string& name, const std::string& located) {
    const fs::path scene = data_dir / name;
    const rt::test::CliRun run = render_cli(scene);
    CHECK(run.exit_code == 2);
    CHECK(run.err == "raylanes: error: " + scene.string() + ":" + located + "\n");
}

}  // namespace

TEST_CASE("a // comment ends at a carriage return, as the parser ends it", "[hostile-scene]") {
    // The parser resumes after the CR; a scanner that ran on to the next LF read past the text.
    CHECK(error_of("cr_comment_unknown_key.json") ==
          "cr_comment_unknown_key.json:2:3: x: unknown key; valid keys are \"camera\", \"render\", \"materials\", "
          "\"objects\", \"lights\"");
    CHECK(error_of("cr_comment_in_array.json") ==
          "cr_comment_in_array.json:1:1: the scene must be a JSON object, got array of 2 elements");
}

TEST_CASE("CR-only and CRLF line endings load like LF and count lines the same", "[hostile-scene]") {
    const rt::Scene lf = rt::load_scene_file((data_dir / "comments_lf.json").string());
    for (const char* name : {"comments_cr.json", "comments_crlf.json", "bom_scene.json"}) {
        INFO(name);
        const rt::Scene s = rt::load_scene_file((data_dir / name).string());
        CHECK(s.camera.eye.y == lf.camera.eye.y);
        CHECK(s.camera.width == lf.camera.width);
        CHECK(s.render.ambient.x == lf.render.ambient.x);
        REQUIRE(s.materials.size() == 1);
        CHECK(s.materials[0].name == "red");
        CHECK(s.materials[0].km.x == lf.materials[0].km.x);
        CHECK(s.spheres.radius.size() == 1);
    }
    // fov_y 400 is on line 3, column 65, whatever ends the lines.
    for (const char* name : {"fov_lf.json", "fov_cr.json", "fov_crlf.json"}) {
        INFO(name);
        CHECK(error_of(name) == std::string(name) + ":3:65: camera.fov_y must be in (0, 180) degrees, got 400");
    }
    expect_cli_error("fov_cr.json", "3:65: camera.fov_y must be in (0, 180) degrees, got 400");
}

TEST_CASE("a key given twice is an error at its second occurrence, at any depth, whatever its values", "[hostile-scene]") {
    CHECK(error_of("dup_object_then_empty.json") == "dup_object_then_empty.json:1:25: camera: duplicate key \"camera\"");
    CHECK(error_of("dup_empty_key.json") == "dup_empty_key.json:1:9: [\"\"]: duplicate key \"\"");
    CHECK(error_of("dup_nested_arrays.json") == "dup_nested_arrays.json:1:16: a: duplicate key \"a\"");
    CHECK(error_of("dup_object_then_number.json") == "dup_object_then_number.json:1:21: camera: duplicate key \"camera\"");
    CHECK(error_of("dup_deep.json") == "dup_deep.json:3:46: materials.m.km: duplicate key \"km\"");
    CHECK(error_of("dup_escaped.json") == "dup_escaped.json:1:10: a: duplicate key \"a\"");
    CHECK(error_of("dup_in_large_object.json") == "dup_in_large_object.json:1:202: k7: duplicate key \"k7\"");
    // The first mistake in the text is the one reported.
    CHECK(error_of("dup_before_syntax_error.json") == "dup_before_syntax_error.json:1:10: a: duplicate key \"a\"");
    expect_cli_error("dup_object_then_empty.json", "1:25: camera: duplicate key \"camera\"");
    expect_cli_error("dup_empty_key.json", "1:9: [\"\"]: duplicate key \"\"");
}

TEST_CASE("only whitespace and comments may follow the scene, and no NUL byte may appear anywhere", "[hostile-scene]") {
    CHECK(error_of("nul_after_value.json") == "nul_after_value.json:1:13: invalid JSON: NUL byte (a scene file is text)");
    CHECK(error_of("nul_in_whitespace.json") == "nul_in_whitespace.json:2:2: invalid JSON: NUL byte (a scene file is text)");
    CHECK(error_of("nul_in_string.json") == "nul_in_string.json:1:14: invalid JSON: NUL byte (a scene file is text)");
    CHECK(error_of("nul_in_comment.json") == "nul_in_comment.json:1:18: invalid JSON: NUL byte (a scene file is text)");
    CHECK(error_of("trailing_garbage.json") ==
          "trailing_garbage.json:2:3: invalid JSON: syntax error while parsing value - invalid literal; last read: "
          "'1}<U+000A>  x'; expected end of input");
    CHECK(error_of("trailing_value.json") ==
          "trailing_value.json:1:15: invalid JSON: syntax error while parsing value - unexpected '{'; expected end of input");
    // A comment after the scene is fine: the scene itself is then checked.
    CHECK(error_of("trailing_comment.json") == "trailing_comment.json:1:1: render: missing required key");
    expect_cli_error("nul_after_value.json", "1:13: invalid JSON: NUL byte (a scene file is text)");
}

TEST_CASE("a long name costs linear time and memory to match against the defined ones", "[hostile-scene]") {
    // A material named with 30000 characters and an object using a near copy of the name:
    // a full edit-distance table was 30001 x 30001 entries (7 GB).
    const std::string name(30000, 'm');
    std::string wrong = name;
    wrong[15000] = 'x';
    const std::string text = scene_with_materials("\"" + name + R"(": {"type": "mirror", "km": [1, 1, 1]})", wrong);
    const auto t0 = std::chrono::steady_clock::now();
    const std::string message = scene_error(text);
    CHECK(seconds_since(t0) < 2.0);
    CHECK(message == "t.json:4:78: objects[0].material: undefined material \"" + std::string(60, 'm') +
                         "...\" (30000 characters); defined materials are \"" + std::string(60, 'm') +
                         "...\" (30000 characters)");
    // Names that share a prefix are still suggested, whatever their lengths.
    CHECK(rt::nearest_name(name + "x", {"red", name}) == name);
    CHECK(rt::nearest_name(std::string(5000, 'a') + "b", {std::string(5000, 'a') + "c"}).empty());
    CHECK(rt::edit_distance(std::string(3000, 'a'), std::string(2000, 'a') + std::string(1000, 'b')) == 1000);
}

TEST_CASE("every user string a message repeats is shortened", "[hostile-scene]") {
    const std::string head(60, 'k');
    SECTION("a 10 MB unknown key") {
        const std::string key(10'000'000, 'k');
        const std::string message = scene_error("{\"" + key + "\": 1}");
        CHECK(message == "t.json:1:2: [\"" + head + "...\" (10000000 characters)]: unknown key; valid keys are \"camera\", "
                         "\"render\", \"materials\", \"objects\", \"lights\"");
    }
    SECTION("a long key that is not an identifier, with a control character") {
        const std::string message = scene_error("{\"\\n" + std::string(100, 'k') + "\": 1}");
        CHECK(message == "t.json:1:2: [\"\\n" + std::string(59, 'k') + "...\" (101 characters)]: unknown key; valid keys are "
                         "\"camera\", \"render\", \"materials\", \"objects\", \"lights\"");
    }
    SECTION("a long string where a number belongs") {
        std::string text = scene_with_materials(R"("m": {"type": "mirror", "km": [1, 1, 1]})", "m");
        const std::string fov = "\"fov_y\": 40";
        text.replace(text.find(fov), fov.size(), "\"fov_y\": \"" + std::string(5000, 'w') + "\"");
        CHECK(scene_error(text) == "t.json:1:79: camera.fov_y must be a number, got string \"" + std::string(60, 'w') +
                                         "...\" (5000 characters)");
    }
    SECTION("a long undefined material, and many defined ones") {
        std::string materials;
        for (int i = 0; i < 1000; ++i)
            materials += (i > 0 ? ", " : "") + std::string("\"m") + std::to_string(i) + R"(": {"type": "mirror", "km": [1, 1, 1]})";
        const std::string message = scene_error(scene_with_materials(materials, std::string(200, 'q')));
        CHECK(message == "t.json:4:78: objects[0].material: undefined material \"" + std::string(60, 'q') +
                             "...\" (200 characters); defined materials are \"m0\", \"m1\", \"m2\", \"m3\", \"m4\", \"m5\", "
                             "\"m6\", \"m7\", \"m8\", \"m9\", \"m10\", \"m11\", ... and 988 more");
    }
    SECTION("a number of 100000 digits") {
        const std::string message = scene_error("{\"camera\": 1" + std::string(100'000, '0') + "}");
        CHECK(message == "t.json:1:12: number 1" + std::string(59, '0') +
                             "... (100001 characters) is out of range; numbers must be finite as 32-bit floats");
    }
    SECTION("an unterminated string of 1 MB") {
        const std::string message = scene_error("{\"camera\": \"" + std::string(1'000'000, 's'));
        CHECK(message.size() < 300);
        CHECK_THAT(message, Catch::StartsWith("t.json:1:1000013: invalid JSON: syntax error while parsing value - "
                                              "invalid string: missing closing quote; last read: '\"sss"));
        CHECK_THAT(message, Catch::EndsWith("... (1000001 characters)'"));
    }
}

TEST_CASE("nesting is bounded: an error at the first value past 256 levels, however deep the file goes", "[hostile-scene]") {
    // The root is level 0: 257 brackets nest 256 levels deep.
    CHECK(scene_error(std::string(257, '[') + std::string(257, ']')) ==
          "t.json:1:1: the scene must be a JSON object, got array of 1 element");
    CHECK(scene_error(std::string(258, '[') + std::string(258, ']')) == "t.json:1:258: JSON nested deeper than 256 levels");
    std::string objects;
    for (int i = 0; i < 300; ++i) objects += "{\"a\":";
    CHECK(scene_error(objects) == "t.json:1:1286: JSON nested deeper than 256 levels");
    // Ten million unclosed brackets: stopped at the bound, not built into a DOM first.
    const auto t0 = std::chrono::steady_clock::now();
    CHECK(scene_error(std::string(10'000'000, '[')) == "t.json:1:258: JSON nested deeper than 256 levels");
    CHECK(seconds_since(t0) < 2.0);
}

TEST_CASE("an object of many keys loads in linear time", "[hostile-scene]") {
    // Each key used to be looked for among those before it: 200000 keys took minutes.
    std::string text = "{\"materials\": {";
    for (int i = 0; i < 200'000; ++i) text += (i > 0 ? ",\"m" : "\"m") + std::to_string(i) + "\":0";
    text += "}}";
    const auto t0 = std::chrono::steady_clock::now();
    CHECK(scene_error(text) == "t.json:1:1: camera: missing required key");
    CHECK(seconds_since(t0) < 15.0);
}

TEST_CASE("unterminated tokens, comments at the end, BOMs, invalid UTF-8, empty files", "[hostile-scene]") {
    CHECK(error_of("unterminated_string.json") ==
          "unterminated_string.json:1:16: invalid JSON: syntax error while parsing value - invalid string: missing "
          "closing quote; last read: '\"abc'");
    CHECK(error_of("unterminated_key.json") ==
          "unterminated_key.json:1:6: invalid JSON: syntax error while parsing object key - invalid string: missing "
          "closing quote; last read: '\"cam'; expected string literal");
    CHECK(error_of("backslash_at_eof.json") ==
          "backslash_at_eof.json:1:17: invalid JSON: syntax error while parsing value - invalid string: forbidden "
          "character after backslash; last read: '\"abc\\'");
    CHECK(error_of("unterminated_block_comment.json") ==
          "unterminated_block_comment.json:2:1: invalid JSON: syntax error while parsing object - invalid comment; "
          "missing closing '*/'; last read: '1 /* never closed<U+000A>'; expected '}'");
    CHECK(error_of("slash_star_at_eof.json") ==
          "slash_star_at_eof.json:1:16: invalid JSON: syntax error while parsing value - invalid comment; missing "
          "closing '*/'; last read: '1}/*'; expected end of input");
    CHECK(error_of("slash_at_eof.json") ==
          "slash_at_eof.json:1:15: invalid JSON: syntax error while parsing value - invalid comment; expecting '/' or "
          "'*' after '/'; last read: '1}/'; expected end of input");
    CHECK(error_of("bom_only.json") == "bom_only.json:1:1: scene file is empty; expected a JSON object");
    CHECK(error_of("bad_bom.json") == "bad_bom.json:1:2: invalid JSON: syntax error while parsing value - invalid BOM; "
                                      "must be 0xEF 0xBB 0xBF if given; last read: '\xEF\xBB{'");
    CHECK(error_of("empty.json") == "empty.json:1:1: scene file is empty; expected a JSON object");
    CHECK(error_of("only_comment.json") == "only_comment.json:1:1: scene file is empty; expected a JSON object");
    CHECK(error_of("only_comment_cr.json") == "only_comment_cr.json:1:1: scene file is empty; expected a JSON object");
    CHECK(error_of("invalid_utf8_string.json") ==
          "invalid_utf8_string.json:1:15: invalid JSON: syntax error while parsing value - invalid string: "
          "ill-formed UTF-8 byte; last read: '\"ab\xFF'");
    CHECK(error_of("invalid_utf8_key.json") ==
          "invalid_utf8_key.json:1:6: invalid JSON: syntax error while parsing object key - invalid string: "
          "ill-formed UTF-8 byte; last read: '\"ca\xC3m'; expected string literal");
    // Comments are not text the scene uses: their bytes are not checked.
    CHECK(error_of("invalid_utf8_comment.json") == "invalid_utf8_comment.json:1:1: render: missing required key");
    CHECK(error_of("huge_exponent.json") ==
          "huge_exponent.json:1:12: number 1e400 is out of range; numbers must be finite as 32-bit floats");
    CHECK(error_of("lone_minus.json") == "lone_minus.json:1:13: invalid JSON: syntax error while parsing value - "
                                         "invalid number; expected digit after '-'; last read: '-}'");
    expect_cli_error("unterminated_block_comment.json",
                     "2:1: invalid JSON: syntax error while parsing object - invalid comment; missing closing '*/'; "
                     "last read: '1 /* never closed<U+000A>'; expected '}'");
    expect_cli_error("empty.json", "1:1: scene file is empty; expected a JSON object");
}
