// BVH traversal: queries whose rays reach the leaves of only some kinds (each kind's ray is prepared on first use), nodes with 1 to 8 children (narrow widths stop at the unused slots), and ties between primitives in different children, equal brute force bit for bit at every width.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "probes/probes.h"
#include "render/intersect.h"
#include "render/scene_data.h"
#include "scene/append_triangle.h"
#include "simd/aligned.h"
#include "probe_rays.h"
#include "test_util.h"

namespace {

using rt::simd::AlignedArray;
using V = rt::Vec3<float>;
using rt::test::Rng;

constexpr float inf = std::numeric_limits<float>::infinity();

rt::Scene empty_scene(const std::string& name) { return rt::test::probe_scene("<trav_test:" + name + ">"); }
using rt::test::add_sphere;
using rt::test::add_triangle;

using Rays = rt::test::ProbeRayColumns;

}  // namespace

TEST_CASE("Traversal: rays that reach the leaves of one kind, the other or both equal brute force", "[trav]") {
    // Spheres around x = -20, triangles around x = +20: a ray from the left cluster towards
    // the right one may reach sphere leaves only, triangle leaves only, or sphere leaves first
    // and triangle leaves later in the same query (its triangle ray prepared then).
    rt::Scene scene = empty_scene("spheres left, triangles right");
    Rng rng(9101);
    for (int i = 0; i < 300; ++i) add_sphere(scene, V(-20, 0, 0) + rng.in_box(6.f), rng.uniform(0.1f, 0.8f));
    for (int i = 0; i < 300; ++i) {
        const V a = V(20, 0, 0) + rng.in_box(6.f);
        add_triangle(scene, a, a + rng.in_box(1.f), a + rng.in_box(1.f));
    }
    Rays rays(6000);
    for (std::size_t i = 0; i < rays.count; ++i) {
        const int from = int(i % 3);  // left cluster, right cluster, or between them
        const V o = from == 0 ? V(-20, 0, 0) + rng.in_box(8.f) : from == 1 ? V(20, 0, 0) + rng.in_box(8.f)
                                                                        : V(0, 0, 0) + rng.in_box(4.f);
        // Aimed at one of the clusters, or anywhere.
        const int to = rng.integer(0, 2);
        const V target = to == 0 ? V(-20, 0, 0) + rng.in_box(6.f) : to == 1 ? V(20, 0, 0) + rng.in_box(6.f)
                                                                         : o + rng.unit();
        rays.set(i, o, rt::normalize(target - o));
    }
    const std::size_t hits = rt::test::check_against_brute_force(rt::make_scene_data(scene), rays, rng, scene.path);
    CHECK(hits > rays.count / 4);  // the rays do reach the primitives
}

TEST_CASE("Traversal: nodes with 1 to 8 children equal brute force at every width", "[trav]") {
    // n spheres on a line collapse into a root of n children up to 8, and beyond 8 into nodes
    // whose child slots are partly unused; narrow widths stop the node test at those slots.
    for (int n = 1; n <= 20; ++n) {
        rt::Scene scene = empty_scene(std::to_string(n) + " spheres on a line, a triangle over each");
        Rng rng(9200 + std::uint32_t(n));
        for (int i = 0; i < n; ++i) {
            const float x = float(i) * 3.f;
            add_sphere(scene, V(x, 0, 0), 1.f);
            // Every other sphere has a triangle above it, in a leaf of its own or shared.
            if (i % 2 == 0) add_triangle(scene, V(x - 1, 2, -1), V(x + 1, 2, -1), V(x, 2, 1));
        }
        Rays rays(800);
        for (std::size_t i = 0; i < rays.count; ++i) {
            const V o(rng.uniform(-5.f, 3.f * float(n) + 5.f), rng.uniform(-6.f, 6.f), rng.uniform(-6.f, 6.f));
            const V target(rng.uniform(-1.f, 3.f * float(n)), rng.uniform(-1.f, 2.5f), rng.uniform(-1.f, 1.f));
            rays.set(i, o, rt::normalize(target - o));
        }
        const std::size_t hits = rt::test::check_against_brute_force(rt::make_scene_data(scene), rays, rng, scene.path);
        CHECK(hits > 0);
    }
}

TEST_CASE("Traversal: rays through shared vertices of a grid find the lowest id from any side at every width", "[trav]") {
    // A 40 x 40 grid of unit cells at z = 0, two triangles per cell (ids 2 (40 j + i) and one
    // more, diagonal from (i, j) to (i + 1, j + 1)): enough for several levels of 8-wide nodes.
    // A ray through a vertex hits every triangle around it at the same t, in different leaves and
    // children; whichever child the walk takes first, the tie goes to the lowest id.
    constexpr int n = 40;
    rt::Scene scene = empty_scene("40 x 40 grid");
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const float x = float(i), y = float(j);
            add_triangle(scene, V(x, y, 0), V(x + 1, y, 0), V(x + 1, y + 1, 0));
            add_triangle(scene, V(x, y, 0), V(x + 1, y + 1, 0), V(x, y + 1, 0));
        }
    const rt::SceneData data = rt::make_scene_data(scene);
    // Straight down onto vertex (3, 3) from z = 4: t = 4; cells (2, 2), (3, 2), (2, 3), (3, 3)
    // meet there, the lowest id is cell (2, 2)'s first triangle, 2 (40 * 2 + 2) = 164.
    rt::Ray<float> down;
    down.org = V(3, 3, 4);
    down.dir = V(0, 0, -1);
    const rt::Hit<float> want = rt::brute_force_closest<float>(data, down, true);
    CHECK(want.t == 4.f);
    CHECK(want.prim == 164);
    Rng rng(9301);
    Rays rays(4000);
    rays.set(0, down.org, down.dir);
    for (std::size_t i = 1; i < rays.count; ++i) {
        // From above or below, at a vertex (a tie of up to six triangles) or a point of an edge.
        const V target = i % 2 == 0 ? V(float(rng.integer(0, n)), float(rng.integer(0, n)), 0)
                                    : V(float(rng.integer(0, n - 1)) + 0.5f, float(rng.integer(0, n)), 0);
        V o = target + rng.in_box(20.f);
        if (std::fabs(o.z) < 1.f) o.z = 1.f;
        rays.set(i, o, rt::normalize(target - o));
    }
    const std::size_t hits = rt::test::check_against_brute_force(data, rays, rng, scene.path);
    CHECK(hits > rays.count / 2);
}

TEST_CASE("Traversal: a leaf group of two triangles, its six padded lanes copies of the second, hits by id at every width", "[trav]") {
    // Two triangles at z = 0 make one leaf: a group of 2, lanes 2 to 7 repeating the second
    // (geometry/leaf_group.h, pad_group). The one-ray test at AVX2 and AVX-512 tests all 8
    // lanes without reading the count (bvh/leaf.h): a ray through the second triangle must
    // still report id 1, and a ray beside both must miss.
    rt::Scene scene = empty_scene("two triangles, one leaf");
    add_triangle(scene, V(0, 0, 0), V(1, 0, 0), V(0, 1, 0));
    add_triangle(scene, V(2, 0, 0), V(3, 0, 0), V(2, 1, 0));
    const rt::SceneData data = rt::make_scene_data(scene);
    REQUIRE(data.wide.groups_of<rt::TriangleKind>().size() == 2);  // group 0 (none) and the leaf's
    CHECK(data.wide.groups_of<rt::TriangleKind>()[1].count == 2);
    // Straight down from z = 5 onto (2.25, 0.25), inside the second triangle: t = 5, id 1.
    rt::Ray<float> down;
    down.org = V(2.25f, 0.25f, 5);
    down.dir = V(0, 0, -1);
    const rt::Hit<float> want = rt::brute_force_closest<float>(data, down, true);
    CHECK(want.t == 5.f);
    CHECK(want.prim == 1);
    Rng rng(9401);
    Rays rays(2000);
    rays.set(0, down.org, down.dir);
    rays.set(1, V(1.5f, 0.25f, 5), V(0, 0, -1));  // between the two: no hit
    for (std::size_t i = 2; i < rays.count; ++i) {
        // Three rays in four aimed inside a triangle (u + v < 1 of its legs), one anywhere near.
        float u = rng.uniform(0.f, 1.f), v = rng.uniform(0.f, 1.f);
        if (u + v >= 1.f) u = 1.f - u, v = 1.f - v;
        const V target = i % 4 == 3 ? V(rng.uniform(-0.5f, 3.5f), rng.uniform(-0.5f, 1.5f), 0)
                                    : V(i % 4 == 1 ? 2.f + u : u, v, 0);
        const V o = target + V(rng.uniform(-3.f, 3.f), rng.uniform(-3.f, 3.f), i % 2 == 0 ? 4.f : -4.f);
        rays.set(i, o, rt::normalize(target - o));
    }
    CHECK(rt::brute_force_closest<float>(data, rays.ray(1), true).prim == rt::no_hit);
    const std::size_t hits = rt::test::check_against_brute_force(data, rays, rng, scene.path);
    CHECK(hits > rays.count / 2);
}
