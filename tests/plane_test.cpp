// Planes (the unbounded primitive kind): ray-plane known answers by hand, the tie rule against BVH primitives, loader errors, shadows, same bits in every mode.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "geometry/plane.h"
#include "render/intersect.h"
#include "render/renderer.h"
#include "scene/describe.h"
#include "scene/load.h"
#include "test_util.h"

namespace {

using rt::test::render_with;
using rt::test::scene_error;

using V = rt::Vec3<float>;

rt::Ray<float> ray(V org, V dir, float t_min = 0.f) {
    rt::Ray<float> r;
    r.org = org;
    r.dir = normalize(dir);
    r.t_min = t_min;
    return r;
}

/// The closest hit of `r` with plane `p` alone (id 7), from a fresh hit.
rt::Hit<float> hit_plane(const rt::PlaneData& p, const rt::Ray<float>& r) {
    rt::Hit<float> h;
    (void)rt::intersect(p, 7, r, h, true);
    return h;
}

std::string scene_text(const std::string& objects, const std::string& lights = "", const std::string& render_extra = "",
                       const std::string& background = "[0, 0, 0]") {
    return R"({ "camera": { "eye": [0, 1, 6], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 45,
              "width": 40, "height": 30 },
  "render": { "samples": 1, "sampler": "center", "max_depth": 3, "background": )" + background + R"(,
              "ambient": [0, 0, 0], "shading": "blinn-phong")" + render_extra + R"( },
  "materials": {
    "grey": {"type": "phong", "ka": [0, 0, 0], "kd": [1, 1, 1], "ks": [0, 0, 0], "shininess": 1},
    "glass": {"type": "dielectric", "ior": 1.5, "fresnel": "schlick"},
    "chrome": {"type": "mirror", "km": [0.9, 0.9, 0.9]} },
  "lights": [ )" + lights + R"( ],
  "objects": [ )" + objects + R"( ] })";
}

const std::string floor_plane = R"({"type": "plane", "point": [0, 0, 0], "normal": [0, 1, 0], "material": "grey"})";

float red(const rt::Image& image, int x, int y) {
    return image.rgb[3 * (std::size_t(y) * std::size_t(image.width) + std::size_t(x))];
}

}  // namespace

TEST_CASE("a ray meets a plane at t = ((p0 - o).n) / (d.n)", "[plane]") {
    // The floor y = 0 through p0 = (1, 0, 2); from o = (0, 3, 0) along (0, -0.6, 0.8):
    // (p0 - o).n = -3 and d.n = -0.6, so t = 5 and the hit point is (0, 0, 4).
    const rt::PlaneData floor{{1.f, 0.f, 2.f}, {0.f, 1.f, 0.f}};
    const rt::Ray<float> r = ray({0.f, 3.f, 0.f}, {0.f, -0.6f, 0.8f});
    const rt::Hit<float> h = hit_plane(floor, r);
    REQUIRE(h.prim == 7);
    CHECK(h.t == Approx(5.f).epsilon(1e-6));
    CHECK(h.t == dot(V(1.f, -3.f, 2.f), V(0.f, 1.f, 0.f)) / dot(r.dir, V(0.f, 1.f, 0.f)));  // the formula's bits
    const V p = r.org + r.dir * h.t;
    CHECK(p.y == Approx(0.f).margin(1e-6));
    CHECK(p.z == Approx(4.f).epsilon(1e-6));

    // A tilted plane: x + y + z = 3 (normal (1,1,1)/sqrt 3 through (1,1,1)), ray from the
    // origin along x: t = (3/sqrt 3) / (1/sqrt 3) = 3.
    const float s = 1.f / std::sqrt(3.f);
    const rt::Hit<float> tilted = hit_plane({{1.f, 1.f, 1.f}, {s, s, s}}, ray({0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}));
    REQUIRE(tilted.prim == 7);
    CHECK(tilted.t == Approx(3.f).epsilon(1e-6));
}

TEST_CASE("a ray parallel to a plane, one lying in it and one whose crossing is behind it miss", "[plane]") {
    const rt::PlaneData floor{{0.f, 0.f, 0.f}, {0.f, 1.f, 0.f}};
    CHECK(hit_plane(floor, ray({0.f, 1.f, 0.f}, {1.f, 0.f, 0.f})).prim == rt::no_hit);  // d.n = 0 above
    CHECK(hit_plane(floor, ray({0.f, 0.f, 0.f}, {0.f, 0.f, 1.f})).prim == rt::no_hit);  // in the plane: 0 / 0
    CHECK(hit_plane(floor, ray({0.f, 1.f, 0.f}, {0.f, 1.f, 0.f})).prim == rt::no_hit);  // t = -1, behind
    // From below the plane is hit as well (it has no back face): t = 2.
    const rt::Hit<float> below = hit_plane(floor, ray({0.f, -2.f, 0.f}, {0.f, 1.f, 0.f}));
    CHECK(below.prim == 7);
    CHECK(below.t == 2.f);
}

TEST_CASE("t_min is respected: a crossing at t_min itself or before it is not a hit", "[plane]") {
    const rt::PlaneData floor{{0.f, 0.f, 0.f}, {0.f, 1.f, 0.f}};
    CHECK(hit_plane(floor, ray({0.f, 5.f, 0.f}, {0.f, -1.f, 0.f}, 4.9f)).t == 5.f);
    CHECK(hit_plane(floor, ray({0.f, 5.f, 0.f}, {0.f, -1.f, 0.f}, 5.f)).prim == rt::no_hit);
    CHECK(hit_plane(floor, ray({0.f, 5.f, 0.f}, {0.f, -1.f, 0.f}, 6.f)).prim == rt::no_hit);
    // Any hit: the open segment (t_min, t_max).
    const rt::Ray<float> r = ray({0.f, 5.f, 0.f}, {0.f, -1.f, 0.f});
    CHECK(rt::occludes(floor, r, 5.5f, true));
    CHECK_FALSE(rt::occludes(floor, r, 5.f, true));
    CHECK_FALSE(rt::occludes(floor, r, 4.f, true));
}

TEST_CASE("one ray against a group of planes gives the bits of each plane broadcast", "[plane]") {
    rt::LeafGroup<rt::PlaneKind> g{};
    rt::Planes planes;
    const float n[5][3] = {{0, 1, 0}, {0.6f, 0.8f, 0}, {0, 0, 1}, {0.48f, 0.6f, 0.64f}, {1, 0, 0}};
    for (int i = 0; i < 5; ++i) {
        planes.px.push_back(0.3f * float(i)), planes.py.push_back(-1.f + 0.7f * float(i)), planes.pz.push_back(-2.f);
        planes.nx.push_back(n[i][0]), planes.ny.push_back(n[i][1]), planes.nz.push_back(n[i][2]);
        planes.material.push_back(0);
        rt::add_to_group(g, planes, std::size_t(i), i);
    }
    for (const V d : {V(0.1f, -1.f, -0.3f), V(-0.7f, 0.2f, -0.5f), V(0.f, 0.f, -1.f)}) {
        const rt::Ray<float> r = ray({0.2f, 1.3f, 4.f}, d);
        const auto one = rt::KindTests<rt::PlaneKind>::one(r);
        for (int c = 0; c < g.count; ++c) {
            float t_group = 0.f;
            const bool meets = rt::KindTests<rt::PlaneKind>::group<float>(g, c, one, true, t_group);
            float t_broadcast = 0.f;
            const rt::PlaneData p = rt::KindTests<rt::PlaneKind>::in_group(g, c);
            const bool meets_broadcast = rt::plane_t(V(p.point), V(p.normal), r.org, r.dir, t_broadcast);
            CHECK(meets == meets_broadcast);
            CHECK(std::memcmp(&t_group, &t_broadcast, sizeof(float)) == 0);
        }
    }
}

TEST_CASE("a plane and a sphere or triangle at the same distance: the lower id (the BVH primitive) wins", "[plane]") {
    // The sphere (id 0) around the origin with radius 1 and the plane y = 1 touch at (0, 1, 0);
    // the ray straight down from y = 5 meets both at exactly t = 4. The plane's id is 2.
    const rt::Scene scene = rt::parse_scene(
        scene_text(R"({"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "grey"},
                      {"type": "triangle", "vertices": [[3, 1, -1], [5, 1, -1], [4, 1, 1]], "material": "grey"},
                      {"type": "plane", "point": [0, 1, 0], "normal": [0, 1, 0], "material": "grey"})"),
        "t.json");
    const rt::SceneData data = rt::make_scene_data(scene);
    REQUIRE(data.ids.count() == 2);
    REQUIRE(data.ids.planes() == 1);
    const rt::Hit<float> on_sphere = rt::intersect_closest<float>(data, ray({0.f, 5.f, 0.f}, {0.f, -1.f, 0.f}), true);
    CHECK(on_sphere.t == 4.f);
    CHECK(on_sphere.prim == 0);
    // The triangle (id 1) lies in the plane: the triangle wins.
    const rt::Hit<float> on_triangle = rt::intersect_closest<float>(data, ray({4.f, 5.f, 0.f}, {0.f, -1.f, 0.f}), true);
    CHECK(on_triangle.t == 4.f);
    CHECK(on_triangle.prim == 1);
    // Beside both, the plane alone at the same t.
    const rt::Hit<float> plane = rt::intersect_closest<float>(data, ray({-3.f, 5.f, 0.f}, {0.f, -1.f, 0.f}), true);
    CHECK(plane.t == 4.f);
    CHECK(plane.prim == 2);
    CHECK(data.ids.decode(2).kind == rt::kind_count);
    CHECK(std::string(data.ids.decode(2).kind_name()) == "plane");
    // The brute force (every primitive in id order) agrees.
    for (const V o : {V(0.f, 5.f, 0.f), V(4.f, 5.f, 0.f), V(-3.f, 5.f, 0.f)}) {
        const rt::Hit<float> a = rt::intersect_closest<float>(data, ray(o, {0.f, -1.f, 0.f}), true);
        const rt::Hit<float> b = rt::brute_force_closest<float>(data, ray(o, {0.f, -1.f, 0.f}), true);
        CHECK(a.prim == b.prim);
        CHECK(a.t == b.t);
    }
}

TEST_CASE("planes occlude: a shadow ray crossing a plane is blocked, one ending before it is not", "[plane]") {
    const rt::Scene scene = rt::parse_scene(scene_text(floor_plane), "t.json");
    const rt::SceneData data = rt::make_scene_data(scene);
    CHECK(rt::occluded<float>(data, ray({0.f, 1.f, 0.f}, {0.f, -1.f, 0.f}), 2.f, true));
    CHECK_FALSE(rt::occluded<float>(data, ray({0.f, 1.f, 0.f}, {0.f, -1.f, 0.f}), 0.5f, true));
    CHECK_FALSE(rt::occluded<float>(data, ray({0.f, 1.f, 0.f}, {0.f, 1.f, 0.f}), 100.f, true));
}

TEST_CASE("a sphere casts its shadow on a plane floor, and a plane shadows what lies beyond it", "[plane][render]") {
    // A light straight down: the floor point under the sphere at (0, 1, 0) is in its shadow; the
    // camera's centre ray (from (0, 1, 6) to the origin) passes beside the sphere (0.99 from its
    // centre) and lands there. The floor's corner pixel is lit either way.
    const std::string light = R"({"type": "directional", "direction": [0, -1, 0], "intensity": [1, 1, 1]})";
    const std::string sphere = R"({"type": "sphere", "center": [0, 1, 0], "radius": 0.5, "material": "grey"})";
    const rt::Scene shadowed = rt::parse_scene(scene_text(floor_plane + ", " + sphere, light), "t.json");
    const rt::Scene unshadowed = rt::parse_scene(scene_text(floor_plane + ", " + sphere, light, R"(, "shadows": false)"), "t.json");
    const rt::RenderResult a = render_with(shadowed, rt::Mode::scalar, rt::simd::Isa::scalar, 1);
    const rt::RenderResult b = render_with(unshadowed, rt::Mode::scalar, rt::simd::Isa::scalar, 1);
    CHECK(red(a.image, 20, 15) == 0.f);
    CHECK(red(b.image, 20, 15) > 0.5f);
    CHECK(red(a.image, 1, 28) > 0.5f);
    CHECK(red(a.image, 1, 28) == red(b.image, 1, 28));

    // A plane between the floor and the light (y = 3, facing down) shadows the whole floor.
    const std::string ceiling = R"({"type": "plane", "point": [0, 3, 0], "normal": [0, -1, 0], "material": "grey"})";
    const rt::Scene covered = rt::parse_scene(scene_text(floor_plane + ", " + ceiling, light), "t.json");
    const rt::RenderResult c = render_with(covered, rt::Mode::scalar, rt::simd::Isa::scalar, 1);
    CHECK(red(c.image, 1, 28) == 0.f);
}

TEST_CASE("a plane scene renders the same bits in every mode, ISA and thread count", "[plane][render][image]") {
    // Floor, a glass plane leaning through a sphere (entering and leaving by its normal's side),
    // a mirror sphere, a triangle lying in the floor (the tie rule at every pixel it covers).
    const rt::Scene scene = rt::parse_scene(
        scene_text(floor_plane + R"(,
            {"type": "plane", "point": [0, 0, -1], "normal": [0.3, 0.1, 1], "material": "glass"},
            {"type": "sphere", "center": [-1, 0.6, 0], "radius": 0.6, "material": "chrome"},
            {"type": "sphere", "center": [1, 0.5, -1.5], "radius": 0.5, "material": "grey"},
            {"type": "triangle", "vertices": [[-2, 0, 2], [2, 0, 2], [0, 0, 0.5]], "material": "chrome"})",
                   R"({"type": "point", "position": [3, 5, 4], "intensity": [1, 1, 1]})", "", "[0.2, 0.3, 0.5]"),
        "t.json");
    const rt::RenderResult reference = render_with(scene, rt::Mode::scalar, rt::simd::Isa::scalar, 1);
    float sum = 0.f;
    for (float v : reference.image.rgb) sum += v;
    CHECK(sum > 0.f);
    for (rt::simd::Isa isa : rt::simd::built_isas()) {
        if (!rt::simd::cpu_supports(isa)) continue;
        for (rt::Mode mode : {rt::Mode::packet, rt::Mode::wavefront}) {
            for (int threads : {1, 2}) {
                INFO("mode " << rt::mode_name(mode) << " isa " << rt::simd::isa_name(isa) << " threads " << threads);
                const rt::RenderResult r = render_with(scene, mode, isa, threads);
                CHECK(std::memcmp(r.image.rgb.data(), reference.image.rgb.data(),
                                  reference.image.rgb.size() * sizeof(float)) == 0);
            }
        }
    }
}

TEST_CASE("plane loader: a unit normal read back, errors name the key path", "[plane][scene]") {
    const rt::Scene scene = rt::parse_scene(
        scene_text(R"({"type": "plane", "point": [1, 2, 3], "normal": [0, 0, -4], "material": "glass"})"), "t.json");
    REQUIRE(scene.planes.size() == 1);
    CHECK(scene.planes.px[0] == 1.f);
    CHECK(scene.planes.py[0] == 2.f);
    CHECK(scene.planes.pz[0] == 3.f);
    CHECK(scene.planes.nx[0] == 0.f);
    CHECK(scene.planes.ny[0] == 0.f);
    CHECK(scene.planes.nz[0] == -1.f);
    CHECK(scene.planes.material[0] == 1);
    CHECK(scene.spheres.size() == 0);

    std::ostringstream info;
    rt::describe_scene(scene, info);
    CHECK_THAT(info.str(), Catch::Contains("1 plane (outside the BVH)"));
    CHECK_THAT(info.str(), Catch::Contains("plane:      point (1, 2, 3), normal (0, 0, -1), material glass"));

    const auto plane = [](const std::string& keys) { return scene_text(R"({"type": "plane", )" + keys + "}"); };
    CHECK_THAT(scene_error(plane(R"("point": [0, 0, 0], "normal": [0, 0, 0], "material": "grey")")),
               Catch::Contains("objects[0].normal must not be zero-length"));
    CHECK_THAT(scene_error(plane(R"("point": [0, 1e39, 0], "normal": [0, 1, 0], "material": "grey")")),
               Catch::Contains("objects[0].point[1]") && Catch::Contains("finite"));
    CHECK_THAT(scene_error(plane(R"("point": [0, 0], "normal": [0, 1, 0], "material": "grey")")),
               Catch::Contains("objects[0].point"));
    CHECK_THAT(scene_error(plane(R"("normal": [0, 1, 0], "material": "grey")")), Catch::Contains("point"));
    CHECK_THAT(scene_error(plane(R"("point": [0, 0, 0], "normal": [0, 1, 0], "material": "gray")")),
               Catch::Contains("undefined material") && Catch::Contains("grey"));
    CHECK_THAT(scene_error(plane(R"("point": [0, 0, 0], "normal": [0, 1, 0], "material": "grey", "radius": 1)")),
               Catch::Contains("radius"));

    std::string many;
    for (int i = 0; i <= 1024; ++i)
        many += std::string(i ? ", " : "") + R"({"type": "plane", "point": [0, 0, 0], "normal": [0, 1, 0], "material": "grey"})";
    CHECK_THAT(scene_error(scene_text(many)), Catch::Contains("objects[1024]") && Catch::Contains("more than 1024 planes"));
}
