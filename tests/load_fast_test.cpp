// The fast path for big scenes (scene/load_fast.h): the same Scene as the exact reader, and every error left to it.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/input_file.h"
#include "scene/load.h"
#include "scene/load_fast.h"

namespace fs = std::filesystem;

namespace {

/// `text` with a comment just before the `]` that closes its objects array (the last `]`
/// before `"lights"` or the end): the fast path declines it, positions before it stay put.
std::string without_fast_path(const std::string& text) {
    const std::size_t objects = text.find("\"objects\"");
    REQUIRE(objects != std::string::npos);
    const std::size_t lights = text.find("\"lights\"", objects);
    const std::size_t close = text.rfind(']', lights == std::string::npos ? std::string::npos : lights);
    REQUIRE(close != std::string::npos);
    return text.substr(0, close) + "/* slow */" + text.substr(close);
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

/// Every array of the two scenes is bit for bit the same, and so are the header fields that matter.
void check_same(const rt::Scene& fast, const rt::Scene& slow) {
    CHECK(fast.path == slow.path);
    CHECK(same_bits(fast.spheres.cx, slow.spheres.cx));
    CHECK(same_bits(fast.spheres.cy, slow.spheres.cy));
    CHECK(same_bits(fast.spheres.cz, slow.spheres.cz));
    CHECK(same_bits(fast.spheres.radius, slow.spheres.radius));
    CHECK(same_bits(fast.spheres.radius2, slow.spheres.radius2));
    CHECK(fast.spheres.radius2.size() == fast.spheres.size());
    CHECK(same_bits(fast.spheres.material, slow.spheres.material));
    const rt::Triangles &f = fast.triangles, &s = slow.triangles;
    for (auto member : {&rt::Triangles::ax, &rt::Triangles::ay, &rt::Triangles::az, &rt::Triangles::bx,
                        &rt::Triangles::by, &rt::Triangles::bz, &rt::Triangles::cx, &rt::Triangles::cy,
                        &rt::Triangles::cz, &rt::Triangles::nx, &rt::Triangles::ny, &rt::Triangles::nz})
        CHECK(same_bits(f.*member, s.*member));
    CHECK(same_bits(f.material, s.material));
    CHECK(fast.materials.size() == slow.materials.size());
    CHECK(fast.lights.size() == slow.lights.size());
    CHECK(fast.camera.width == slow.camera.width);
    CHECK(fast.render.samples == slow.render.samples);
    CHECK(fast.degenerate_triangles_skipped == slow.degenerate_triangles_skipped);
}

const std::string header = R"({
  "camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 45, "width": 8, "height": 8},
  "render": {"samples": 1, "sampler": "center", "max_depth": 1, "background": [0, 0, 0], "ambient": [0, 0, 0], "shading": "flat"},
  "materials": {"red": {"type": "mirror", "km": [1, 0, 0]}, "blue": {"type": "mirror", "km": [0, 0, 1]}},
  "objects": [
)";

/// A scene of `n` spheres, one a line, with sphere `bad` (if any) written as `bad_object`.
std::string spheres(int n, int bad = -1, const std::string& bad_object = "") {
    std::ostringstream out;
    out << header;
    for (int i = 0; i < n; ++i) {
        if (i > 0) out << ",\n";
        if (i == bad) out << bad_object;
        else out << R"(    {"type": "sphere", "center": [)" << i << ", " << -i * 0.25 << R"(, 1.5], "radius": 0.5, "material": ")"
                 << (i % 3 ? "red" : "blue") << "\"}";
    }
    out << "\n  ]\n}\n";
    return out.str();
}

/// The message parse_scene gives for `text` ("no error" if none).
std::string error_of(const std::string& text) {
    try {
        (void)rt::parse_scene(text, "s.json");
    } catch (const rt::Error& e) {
        return e.what();
    }
    return "no error";
}

}  // namespace

TEST_CASE("the fast path gives the exact reader's scene for every sphere and triangle scene in scenes/", "[load-fast]") {
    std::size_t fast_scenes = 0;
    for (const auto& entry : fs::recursive_directory_iterator(fs::path(RT_SOURCE_DIR) / "scenes")) {
        if (entry.path().extension() != ".json") continue;
        const std::string path = entry.path().string();
        INFO(path);
        const std::string text = rt::read_input_file(path, "scene file");
        std::optional<rt::Scene> fast;
        try {
            fast = rt::parse_scene_fast(text, path);
        } catch (const rt::Error& e) {
            FAIL("the fast path threw: " << e.what());
        }
        if (!fast) continue;  // meshes, or something else it leaves to parse_scene
        ++fast_scenes;
        check_same(*fast, rt::parse_scene(without_fast_path(text), path));
    }
    CHECK(fast_scenes >= 4);  // spheres_2000, sphere_field_100k, many_spheres, glass_heavy, ...
}

TEST_CASE("numbers in every JSON form round as nlohmann's do", "[load-fast]") {
    std::mt19937_64 rng(20261217);
    std::ostringstream out;
    out << header;
    const char* fixed[] = {"0", "-0", "-0.0", "1e-7", "1E+2", "123456789012345678", "0.1000000000000000055511151231257827",
                           "3.4028234e38", "-3.4028235e38", "1.17549435e-38", "1e-45", "7.006492e-46", "0.30000000000000004",
                           "9007199254740993", "1e22", "1e23", "2.5e-23", "123456.7890123456789", "1.0000000596046448"};
    int count = 0;
    const auto sphere = [&](const std::string& x, const std::string& y, const std::string& z) {
        if (count++ > 0) out << ",\n";
        out << R"(    {"type": "sphere", "center": [)" << x << ", " << y << ", " << z << R"(], "radius": 1, "material": "red"})";
    };
    for (const char* a : fixed)
        for (const char* b : fixed) sphere(a, b, "0");
    std::uniform_int_distribution<int> exponent(-40, 37), digits(1, 20);
    for (int i = 0; i < 3000; ++i) {
        const int n = digits(rng);
        std::ostringstream x;
        if (rng() % 2) x << '-';
        for (int k = 0; k < n; ++k) {
            if (i % 3 == 0 && n >= 2 && k == n - n / 2) x << '.';
            x << static_cast<char>('0' + (k == 0 ? 1 + rng() % 9 : rng() % 10));
        }
        if (i % 2 == 0) x << 'e' << exponent(rng) - n + 1;
        sphere(x.str(), std::to_string(i), "-1.5");
    }
    out << "\n  ]\n}\n";
    const std::string text = out.str();
    const std::optional<rt::Scene> fast = rt::parse_scene_fast(text, "s.json");
    REQUIRE(fast);
    CHECK(fast->spheres.size() == static_cast<std::size_t>(count));
    check_same(*fast, rt::parse_scene(without_fast_path(text), "s.json"));
}

TEST_CASE("anything unusual or wrong in the objects is left to the exact reader and its message", "[load-fast]") {
    REQUIRE(rt::parse_scene_fast(spheres(50), "s.json"));
    const std::string cases[] = {
        R"(    {"type": "sphere", "center": [0, 0, 0], "radius": -1, "material": "red"})",
        R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 0, "material": "red"})",
        R"(    {"type": "sphere", "center": [0, 0, 1e39], "radius": 1, "material": "red"})",
        R"(    {"type": "sphere", "center": [0, 0], "radius": 1, "material": "red"})",
        R"(    {"type": "sphere", "center": [0, 0, 0, 0], "radius": 1, "material": "red"})",
        R"(    {"type": "sphere", "center": [0, 0, "0"], "radius": 1, "material": "red"})",
        R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "rde"})",
        R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "red", "radius": 2})",
        R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "materail": "red"})",
        R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1})",
        R"(    {"type": "spehre", "center": [0, 0, 0], "radius": 1, "material": "red"})",
        R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 01, "material": "red"})",
        R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1., "material": "red"})",
        R"(    {"type": "sphere", "center": [0, 0, 0], "radius": +1, "material": "red"})",
        R"(    {"type": "sphere", "center": [0, 0, 0], "radius": NaN, "material": "red"})",
        R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1e400, "material": "red"})",
        R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "red",})",
        R"(    {"type": "sphere", "center": [0, 0, 0] "radius": 1, "material": "red"})",
        "    {\"type\": \"sphere\", \"center\": [0, 0, 0], \"radius\": 1, \"material\": \"r\xc3\xa9" "d\"}",
        R"(    {"type": "triangle", "vertices": [[0, 0, 0], [1, 0, 0], [2, 0, 0]], "material": "red"})",
        R"(    {"type": "triangle", "vertices": [[0, 0, 0], [1, 0, 0]], "material": "red"})",
        R"(    {"type": "mesh", "file": "missing.obj", "material": "red"})",
        R"(    {})",
        R"(    [])",
        R"(    42)",
    };
    for (const std::string& bad : cases) {
        INFO(bad);
        const std::string text = spheres(50, 30, bad);
        CHECK_FALSE(rt::parse_scene_fast(text, "s.json"));
        const std::string message = error_of(text);
        CHECK(message != "no error");
        // The exact reader's own message, where the fast path had no say at all.
        CHECK(message == error_of(without_fast_path(text)));
    }
    SECTION("and so is anything unusual in or around them, valid or not") {
        // Declined, parse_scene's exact reader decides: parse_scene = fast ? *fast : exact.
        const std::string good = spheres(20);
        for (const std::string& text :
             {good + "trailing", good.substr(0, good.size() - 3), "\xEF\xBB\xBF" + good, good + "// a comment\r\n",
              std::string(good).insert(good.find("\"objects\""), "\"objects\": [],\n  "),
              std::string(good).replace(good.find("\"render\""), 8, "\"rendre\""), spheres(20, 5, R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "r\u0065d"})"),
              spheres(20, 5, R"(    {"type": "sphere", /* a comment */ "center": [0, 0, 0], "radius": 1, "material": "red"})"),
              spheres(20, 5, "    {\"type\": \"sphere\", \"center\": [0, 0, 0], \"radius\": 1, \"material\": \"red\", \"x\u00e9\": 1}")}) {
            INFO(text.substr(0, 40));
            CHECK_FALSE(rt::parse_scene_fast(text, "s.json"));
        }
        CHECK(error_of(good + "trailing") != "no error");
        CHECK(error_of(std::string(good).replace(good.find("\"render\""), 8, "\"rendre\"")).find("did you mean \"render\"?") !=
              std::string::npos);
        const std::string escaped = spheres(20, 5, R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "r\u0065d"})");
        check_same(rt::parse_scene(escaped, "s.json"), rt::parse_scene(spheres(20, 5, R"(    {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "red"})"), "s.json"));
    }
}
