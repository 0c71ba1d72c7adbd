// The primitive layer (geometry/): the id type, each kind's bounds and leaf packing, the kind list, the tie rule.
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/all_kinds.h"
#include "geometry/primitives.h"
#include "scene/scene.h"

namespace {

void add_sphere(rt::Spheres& s, float x, float y, float z, float r) {
    s.add(x, y, z, r, 0);
}

void add_triangle(rt::Triangles& t, rt::Float3 a, rt::Float3 b, rt::Float3 c) {
    t.ax.push_back(a.x), t.ay.push_back(a.y), t.az.push_back(a.z);
    t.bx.push_back(b.x), t.by.push_back(b.y), t.bz.push_back(b.z);
    t.cx.push_back(c.x), t.cy.push_back(c.y), t.cz.push_back(c.z);
    t.nx.push_back(0), t.ny.push_back(0), t.nz.push_back(1);
    t.material.push_back(0);
}

void check_box(const rt::Box3& b, rt::Float3 lo, rt::Float3 hi) {
    CHECK(b.lo[0] == lo.x);
    CHECK(b.lo[1] == lo.y);
    CHECK(b.lo[2] == lo.z);
    CHECK(b.hi[0] == hi.x);
    CHECK(b.hi[1] == hi.y);
    CHECK(b.hi[2] == hi.z);
}

/// Three spheres and two triangles: ids 0..2 are the spheres, 3..4 the triangles.
rt::Scene mixed_scene() {
    rt::Scene s;
    add_sphere(s.spheres, 1, 2, 3, 0.5f);
    add_sphere(s.spheres, -4, 0, 0, 2);
    add_sphere(s.spheres, 0, 0, 8, 1);
    add_triangle(s.triangles, {0, 5, -1}, {2, -1, 0}, {1, 1, 4});
    add_triangle(s.triangles, {-10, 0, 0}, {0, 0, 0}, {0, 3, 0});
    return s;
}

}  // namespace

TEST_CASE("primitive kinds are listed spheres first, then triangles", "[primitives]") {
    STATIC_REQUIRE(rt::kind_count == 2);
    STATIC_REQUIRE(rt::kind_ordinal<rt::SphereKind> == 0);
    STATIC_REQUIRE(rt::kind_ordinal<rt::TriangleKind> == 1);
    std::string order, reversed;
    rt::for_each_kind([&](auto kind) { order += std::string(decltype(kind)::plural) + " "; });
    rt::for_each_kind_reversed([&](auto kind) { reversed += std::string(decltype(kind)::plural) + " "; });
    CHECK(order == "spheres triangles ");
    CHECK(reversed == "triangles spheres ");
}

TEST_CASE("primitive ids: sphere i is i, triangle j is the sphere count plus j", "[primitives]") {
    const rt::Scene s = mixed_scene();
    const rt::PrimIds ids(s.primitives());
    CHECK(ids.count() == 5);
    CHECK(ids.first(0) == 0);
    CHECK(ids.first(1) == 3);
    CHECK(ids.encode<rt::SphereKind>(2) == 2);
    CHECK(ids.encode<rt::TriangleKind>(0) == 3);
    CHECK(ids.encode<rt::TriangleKind>(1) == 4);
    CHECK(ids.decode(0) == rt::PrimId{0, 0});
    CHECK(ids.decode(2) == rt::PrimId{0, 2});
    CHECK(ids.decode(3) == rt::PrimId{1, 0});
    CHECK(ids.decode(4) == rt::PrimId{1, 1});
    // The lane forms, at width 1.
    CHECK(rt::is_kind<rt::SphereKind, float>(ids, 2));
    CHECK_FALSE(rt::is_kind<rt::SphereKind, float>(ids, 3));
    CHECK(rt::is_kind<rt::TriangleKind, float>(ids, 3));
    CHECK_FALSE(rt::is_kind<rt::TriangleKind, float>(ids, 0));
    CHECK(rt::index_in_kind<rt::SphereKind, float>(ids, 1) == 1);
    CHECK(rt::index_in_kind<rt::TriangleKind, float>(ids, 4) == 1);
}

TEST_CASE("primitive ids without spheres start the triangles at 0", "[primitives]") {
    rt::Scene s;
    add_triangle(s.triangles, {0, 0, 0}, {1, 0, 0}, {0, 1, 0});
    const rt::PrimIds ids(s.primitives());
    CHECK(ids.count() == 1);
    CHECK(ids.encode<rt::TriangleKind>(0) == 0);
    CHECK(ids.decode(0) == rt::PrimId{1, 0});
    CHECK(rt::is_kind<rt::TriangleKind, float>(ids, 0));
    CHECK_FALSE(rt::is_kind<rt::SphereKind, float>(ids, 0));
}

TEST_CASE("a sphere's box is its centre minus and plus its radius", "[primitives]") {
    const rt::Scene s = mixed_scene();
    check_box(rt::SphereKind::box(s.spheres, 0), {0.5f, 1.5f, 2.5f}, {1.5f, 2.5f, 3.5f});
    check_box(rt::SphereKind::box(s.spheres, 1), {-6, -2, -2}, {-2, 2, 2});
}

TEST_CASE("a triangle's box spans its least and greatest vertex coordinates", "[primitives]") {
    const rt::Scene s = mixed_scene();
    // a = (0, 5, -1), b = (2, -1, 0), c = (1, 1, 4)
    check_box(rt::TriangleKind::box(s.triangles, 0), {0, -1, -1}, {2, 5, 4});
    // flat in z: the box is too
    check_box(rt::TriangleKind::box(s.triangles, 1), {-10, 0, 0}, {0, 3, 0});
}

TEST_CASE("primitive boxes come in id order and their union is the scene's bounds", "[primitives]") {
    const rt::Scene s = mixed_scene();
    const rt::PrimIds ids(s.primitives());
    std::vector<rt::Box3> boxes(3);
    rt::primitive_boxes(s.primitives(), ids, 2, 5, boxes.data());  // sphere 2, triangles 0 and 1
    check_box(boxes[0], {-1, -1, 7}, {1, 1, 9});
    check_box(boxes[1], {0, -1, -1}, {2, 5, 4});
    check_box(boxes[2], {-10, 0, 0}, {0, 3, 0});
    const rt::Box3 all = rt::primitive_bounds(s.primitives());
    check_box(all, {-10, -2, -2}, {2, 5, 9});
    CHECK(rt::primitive_bounds(rt::Scene{}.primitives()).empty());
}

TEST_CASE("box area: 2 (xy + yz + zx), 0 for an empty box", "[primitives]") {
    const float lo[3] = {0, 0, 0}, hi[3] = {1, 2, 3};
    CHECK(rt::box_area(lo, hi) == 22.0);
    CHECK(rt::half_area(1.f, 2.f, 3.f) == 11.f);
    const rt::Box3 empty;
    CHECK(rt::box_area(empty.lo, empty.hi) == 0.0);
}

TEST_CASE("leaf packing: rows per kind, padding lanes repeat the last primitive", "[primitives]") {
    const rt::Scene s = mixed_scene();
    rt::SphereGroup g;
    for (std::size_t i = 0; i < 3; ++i) rt::add_to_group(g, s.spheres, i, std::int32_t(10 + i));
    rt::pad_group(g);
    CHECK(g.count == 3);
    const float last[4] = {0, 0, 8, 1};  // sphere 2: cx, cy, cz, radius
    for (int k = 0; k < rt::group_lanes; ++k) {
        INFO("lane " << k);
        CHECK(g.id[k] == (k < 3 ? 10 + k : 12));
        if (k >= 2)
            for (int r = 0; r < 4; ++r) CHECK(g.v[r][k] == last[r]);
    }
    CHECK(g.v[0][0] == 1.f);
    CHECK(g.v[3][1] == 2.f);

    rt::TriangleGroup t;
    rt::add_to_group(t, s.triangles, 0, 3);
    rt::pad_group(t);
    const float rows[9] = {0, 5, -1, 2, -1, 0, 1, 1, 4};
    for (int k = 0; k < rt::group_lanes; ++k) {
        CHECK(t.id[k] == 3);
        for (int r = 0; r < 9; ++r) CHECK(t.v[r][k] == rows[r]);
    }
}

TEST_CASE("the tie rule: nearer wins, equal distance goes to the lower id", "[primitives]") {
    CHECK(rt::beats<float>(1.f, 7, 2.f, 3));
    CHECK_FALSE(rt::beats<float>(2.f, 1, 1.f, 3));
    CHECK(rt::beats<float>(2.f, 1, 2.f, 3));
    CHECK_FALSE(rt::beats<float>(2.f, 3, 2.f, 3));
    CHECK_FALSE(rt::beats<float>(2.f, 4, 2.f, 3));
    // no hit yet (id -1): a candidate at the far end is not taken
    CHECK_FALSE(rt::beats<float>(5.f, 0, 5.f, rt::no_hit));
}

TEST_CASE("a kind's group test and its broadcast test give the same bits", "[primitives]") {
    const rt::Scene s = mixed_scene();
    rt::Ray<float> ray;
    ray.org = {0.9f, 1.9f, -5.f};
    ray.dir = {0.f, 0.f, 1.f};
    rt::SphereGroup sg;
    for (std::size_t i = 0; i < 3; ++i) rt::add_to_group(sg, s.spheres, i, std::int32_t(i));
    rt::pad_group(sg);
    rt::TriangleGroup tg;
    for (std::size_t i = 0; i < 2; ++i) rt::add_to_group(tg, s.triangles, i, std::int32_t(3 + i));
    rt::pad_group(tg);
    using ST = rt::KindTests<rt::SphereKind>;
    using TT = rt::KindTests<rt::TriangleKind>;
    const ST::One sr = ST::one(ray);
    const TT::One tr = TT::one(ray);
    int hits = 0;
    for (int k = 0; k < 3; ++k) {
        float lane_t = 0.f, t = 0.f;
        const bool lane = ST::group<float>(sg, k, sr, true, lane_t);
        const bool meets = rt::sphere_t(ST::at(s.spheres, std::size_t(k)), ray, t);
        CHECK(lane == meets);
        if (meets) CHECK(lane_t == t);
        hits += meets;
    }
    for (int k = 0; k < 2; ++k) {
        float lane_t = 0.f;
        const bool lane = TT::group<float>(tg, k, tr, true, lane_t);
        const rt::Watertight<float> w = rt::solve_watertight(TT::at(s.triangles, std::size_t(k)), TT::packet(ray));
        CHECK(lane == w.valid);
        if (w.valid) CHECK(lane_t == w.t);
        hits += w.valid;
    }
    CHECK(hits == 2);  // sphere 0 (through its centre's column) and triangle 0
}
