// Packet traversal of meshes: the packet bounds' node test (bvh/node_test.h) and leaf cull (bvh/leaf.h) never cull a child or primitive some lane reaches, and coherent mesh packets (camera tiles, shadow rays) equal brute force at every width.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "bvh/leaf.h"
#include "bvh/node_test.h"
#include "bvh/packet_plan.h"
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
// Four lanes: the node test then runs in two chunks of four children, as on SSE.
using Float = rt::simd::Batch<xsimd::sse2>;
constexpr int lanes = rt::simd::lanes<Float>;

constexpr float inf = std::numeric_limits<float>::infinity();

/// A node of `children` random boxes in [-4, 4]^3 (the remaining slots unused, as the collapse
/// leaves them: inverted boxes, child == wide_empty).
rt::WideNode random_node(Rng& rng, int children) {
    rt::WideNode node{};
    float* rows[3] = {node.x, node.y, node.z};
    for (int k = 0; k < rt::wide_arity; ++k) {
        node.child[k] = k < children ? k + 1 : rt::wide_empty;
        for (int a = 0; a < 3; ++a) {
            float lo = rng.uniform(-4.f, 4.f), hi = lo + rng.uniform(0.f, 2.f);
            if (k >= children) lo = 1e30f, hi = -1e30f;
            rows[a][k] = lo;
            rows[a][rt::wide_arity + k] = hi;
        }
    }
    return node;
}

Float lanes_of(const float (&v)[lanes]) { return Float::load_unaligned(v); }

}  // namespace

TEST_CASE("Packet bounds: the node test never culls a child that some lane of an ordered packet reaches", "[trav]") {
    Rng rng(6101);
    long lane_hits = 0, culled = 0, all_miss = 0, wrong = 0;  // culled, all_miss: tight packets only
    std::ostringstream first;
    for (int trial = 0; trial < 20000; ++trial) {
        // A packet in one octant: origins in a small or a large box, directions around one axis
        // (spread up to 0.05 or 1 per component), segments (t_min, t_far) per lane.
        const V centre = rng.in_box(6.f);
        const float spread = rng.chance(0.5) ? 0.05f : 2.f;
        // Aimed into the node's region, so that many children are reached.
        const V to = rng.in_box(3.f) - centre;
        const V main = rt::dot(to, to) > 0.01f ? rt::normalize(to) : rng.unit();
        const float sx = main.x < 0 ? -1.f : 1.f, sy = main.y < 0 ? -1.f : 1.f, sz = main.z < 0 ? -1.f : 1.f;
        float ox[lanes], oy[lanes], oz[lanes], dx[lanes], dy[lanes], dz[lanes], tmin[lanes], tfar[lanes];
        const float dir_spread = rng.chance(0.5) ? 0.05f : 1.f;
        for (int l = 0; l < lanes; ++l) {
            const V o = centre + rng.in_box(spread);
            ox[l] = o.x, oy[l] = o.y, oz[l] = o.z;
            // Same signs as `main` on every axis; sometimes a component of exactly zero.
            const auto comp = [&](float m, float s) {
                if (s > 0.f && rng.chance(0.05)) return 0.f;
                return s * std::fabs(m + rng.uniform(-dir_spread, dir_spread));
            };
            dx[l] = comp(main.x, sx), dy[l] = comp(main.y, sy), dz[l] = comp(main.z, sz);
            tmin[l] = rng.chance(0.7) ? 0.f : rng.uniform(0.f, 3.f);
            tfar[l] = rng.chance(0.3) ? inf : tmin[l] + rng.uniform(0.f, 12.f);
        }
        rt::Ray<Float> ray;
        ray.org = {lanes_of(ox), lanes_of(oy), lanes_of(oz)};
        ray.dir = {lanes_of(dx), lanes_of(dy), lanes_of(dz)};
        ray.t_min = lanes_of(tmin);
        const Float t_far = lanes_of(tfar);
        const rt::Vec3<Float> inv = rt::safe_inverse(ray.dir);
        // Some lanes inactive: the bounds cover only the live ones.
        const std::uint32_t live_bits = rng.chance(0.3) ? std::uint32_t(rng.integer(1, (1 << lanes) - 1)) : (1u << lanes) - 1;
        const rt::simd::Mask<Float> live = rt::simd::from_bitmask<Float>(live_bits);
        const rt::WideBvh empty_tree;
        int near_row[3] = {0, 0, 0};
        REQUIRE(rt::plan_packet(empty_tree, ray, inv, live, near_row) == rt::PacketPlan::ordered);
        rt::PacketBounds bounds{};
        REQUIRE(rt::bound_packet(ray, inv, live, near_row, bounds));
        const rt::WideNode node = random_node(rng, rng.integer(1, rt::wide_arity));
        const std::uint32_t kept = rt::packet_children<Float>(node, bounds, rt::lane_max<Float>(t_far, live));
        for (int k = 0; k < rt::wide_arity; ++k) {
            if (node.child[k] == rt::wide_empty) {
                if ((kept >> k) & 1u) ++wrong, first << "trial " << trial << ": unused slot " << k << " kept\n";
                continue;
            }
            Float near;
            const std::uint32_t hit = rt::simd::bitmask(
                live && rt::child_hits(node, k, true, near_row[0], near_row[1], near_row[2], ray, inv, t_far, near));
            lane_hits += hit != 0;
            const bool tight = spread < 1.f && dir_spread < 1.f;
            if (tight && hit == 0) ++all_miss;
            if (tight && hit == 0 && !((kept >> k) & 1u)) ++culled;
            if (hit != 0 && !((kept >> k) & 1u) && wrong++ < 4)
                first << "trial " << trial << ": child " << k << " culled, lanes " << hit << " reach it\n";
        }
    }
    INFO(lane_hits << " children reached by some lane, " << all_miss << " by none, " << culled
                   << " of those culled; first problems:\n" << first.str());
    CHECK(wrong == 0);
    CHECK(lane_hits > 2000);  // the packets do reach children
    // The bounds are loose (the box of the lanes, not the lanes), but they cull most all-miss
    // children of tight packets.
    CHECK(culled > all_miss / 2);
}

namespace {

/// A heightfield of 2 n^2 triangles over [-1, 1]^2 in x, z, height a sum of sines.
rt::Scene terrain(int n) {
    rt::Scene s = rt::test::grey_scene("<trav_packet_test:terrain>",
                                       rt::CameraSpec{{0.f, 0.9f, 1.8f}, {0.f, 0.f, 0.f}, {0, 1, 0}, 50.f, 64, 64});
    const auto h = [](float x, float z) {
        return 0.08f * std::sin(7.f * x) + 0.06f * std::cos(9.f * z + 1.f) + 0.03f * std::sin(23.f * (x + z));
    };
    const auto p = [&](int i, int j) {
        const float x = -1.f + 2.f * float(i) / float(n), z = -1.f + 2.f * float(j) / float(n);
        return rt::Float3{x, h(x, z), z};
    };
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            (void)rt::append_triangle(s.triangles, p(i, j), p(i + 1, j), p(i, j + 1), 0);
            (void)rt::append_triangle(s.triangles, p(i + 1, j), p(i + 1, j + 1), p(i, j + 1), 0);
        }
    return s;
}

using Rays = rt::test::ProbeRayColumns;

}  // namespace

TEST_CASE("Packet traversal: camera tiles and shadow rays over a terrain equal brute force at every width", "[trav]") {
    rt::Scene scene = terrain(48);
    const rt::SceneData data = rt::make_scene_data(scene);
    Rng rng(6202);
    // Primary rays in 4x4 tiles (16 consecutive rays a tile: one packet at every width), from
    // a camera above the terrain looking down at it: every packet shares its octant.
    constexpr int size = 64;
    const V eye(0.f, 0.9f, 1.8f);
    Rays primary(size * size);
    std::size_t i = 0;
    for (int ty = 0; ty < size; ty += 4)
        for (int tx = 0; tx < size; tx += 4)
            for (int y = ty; y < ty + 4; ++y)
                for (int x = tx; x < tx + 4; ++x) {
                    const V target(-1.2f + 2.4f * (float(x) + 0.5f) / size, 0.f, -1.2f + 2.4f * (float(y) + 0.5f) / size);
                    primary.set(i++, eye, rt::normalize(target - eye));
                }
    const std::size_t hits = rt::test::check_against_brute_force(data, primary, rng, "primary tiles");
    CHECK(hits > primary.count / 2);
    // Shadow rays: from each primary hit (lifted along +y) towards a low light, so ridges block
    // some; rays of missed pixels start on the ground plane y = 0.
    const V light(-3.f, 0.6f, -2.f);
    Rays shadow(primary.count);
    for (std::size_t k = 0; k < primary.count; ++k) {
        const rt::Ray<float> r = primary.ray(k);
        const rt::Hit<float> h = rt::brute_force_closest<float>(data, r, true);
        const float t = h.prim != rt::no_hit ? h.t : -r.org.y / r.dir.y;
        const V p = r.org + r.dir * t + V(0.f, 1e-4f, 0.f);
        shadow.set(k, p, rt::normalize(light - p));
    }
    const std::size_t blocked = rt::test::check_against_brute_force(data, shadow, rng, "shadow rays");
    CHECK(blocked > 0);
}

TEST_CASE("Packet leaves: a group is tested lane by lane when twice its lanes times its chunks are at most its primitives", "[trav]") {
    // Four lanes (SSE): a group of 8 is two chunks of 4.
    CHECK(rt::by_lanes<Float>(8, 2));   // 2 * 2 * 2 = 8 <= 8
    CHECK(!rt::by_lanes<Float>(8, 3));  // 12 > 8
    CHECK(rt::by_lanes<Float>(4, 2));   // 2 * 2 * 1 = 4 <= 4
    CHECK(!rt::by_lanes<Float>(3, 2));  // 4 > 3
    CHECK(!rt::by_lanes<Float>(1, 1));  // 2 > 1: one primitive is broadcast
}

TEST_CASE("Packet leaves: packets of few live lanes over a terrain equal brute force at every width", "[trav]") {
    // Camera rays and shadow rays as in the case above, with one ray in 5 or in 13 live: packets
    // of 1-4 live lanes, whose leaves are tested lane by lane (bvh/leaf.h, by_lanes).
    rt::Scene scene = terrain(48);
    const rt::SceneData data = rt::make_scene_data(scene);
    Rng rng(6303);
    constexpr int size = 64;
    const V eye(0.f, 0.9f, 1.8f), light(-3.f, 0.6f, -2.f);
    Rays primary(size * size), shadow(size * size);
    for (int k = 0; k < size * size; ++k) {
        const int x = k % size, y = k / size;
        const V target(-1.2f + 2.4f * (float(x) + 0.5f) / size, 0.f, -1.2f + 2.4f * (float(y) + 0.5f) / size);
        primary.set(std::size_t(k), eye, rt::normalize(target - eye));
        const rt::Ray<float> r = primary.ray(std::size_t(k));
        const rt::Hit<float> h = rt::brute_force_closest<float>(data, r, true);
        const float t = h.prim != rt::no_hit ? h.t : -r.org.y / r.dir.y;
        const V p = r.org + r.dir * t + V(0.f, 1e-4f, 0.f);
        shadow.set(std::size_t(k), p, rt::normalize(light - p));
    }
    for (std::size_t every : {std::size_t(5), std::size_t(13)}) {
        CHECK(rt::test::check_against_brute_force(data, primary, rng, "primary, sparse", every) > primary.count / 2);
        CHECK(rt::test::check_against_brute_force(data, shadow, rng, "shadow, sparse", every) > 0);
    }
}

namespace {

/// Rays in lanes (origins, directions, t_min) from per-lane values.
rt::Ray<Float> packet_of(const float (&ox)[lanes], const float (&oy)[lanes], const float (&oz)[lanes],
                         const float (&dx)[lanes], const float (&dy)[lanes], const float (&dz)[lanes],
                         const float (&tmin)[lanes]) {
    rt::Ray<Float> ray;
    ray.org = {lanes_of(ox), lanes_of(oy), lanes_of(oz)};
    ray.dir = {lanes_of(dx), lanes_of(dy), lanes_of(dz)};
    ray.t_min = lanes_of(tmin);
    return ray;
}

/// A triangle group from up to 8 triangles (a, b, c each), padded as the collapse pads it.
rt::TriangleGroup triangle_group(const std::vector<std::array<V, 3>>& tris) {
    rt::TriangleGroup g{};
    for (const auto& t : tris) {
        for (int v = 0; v < 3; ++v) {
            g.v[3 * v + 0][g.count] = t[std::size_t(v)].x;
            g.v[3 * v + 1][g.count] = t[std::size_t(v)].y;
            g.v[3 * v + 2][g.count] = t[std::size_t(v)].z;
        }
        g.id[g.count] = g.count;
        ++g.count;
    }
    rt::pad_group(g);
    return g;
}

}  // namespace

TEST_CASE("Leaf cull: a triangle group's primitives outside the packet's bounds are culled, the padded ones kept", "[trav]") {
    // Four rays straight down -z from the corners of [0, 1]^2 at z = 5, t_min 0.
    const float ox[lanes] = {0, 1, 0, 1}, oy[lanes] = {0, 0, 1, 1}, oz[lanes] = {5, 5, 5, 5};
    const float dx[lanes] = {0, 0, 0, 0}, dy[lanes] = {0, 0, 0, 0}, dz[lanes] = {-1, -1, -1, -1};
    const float tmin[lanes] = {0, 0, 0, 0};
    const rt::Ray<Float> ray = packet_of(ox, oy, oz, dx, dy, dz, tmin);
    const rt::Vec3<Float> inv = rt::safe_inverse(ray.dir);
    const rt::simd::Mask<Float> live(true);
    int near_row[3] = {0, 0, 0};
    const rt::WideBvh empty_tree;
    REQUIRE(rt::plan_packet(empty_tree, ray, inv, live, near_row) == rt::PacketPlan::ordered);
    rt::PacketBounds bounds{};
    REQUIRE(rt::bound_packet(ray, inv, live, near_row, bounds));
    const rt::TriangleGroup g = triangle_group({
        {V(0.2f, 0.2f, 0.f), V(0.8f, 0.2f, 0.f), V(0.5f, 0.8f, 0.f)},     // 0: under the packet, kept
        {V(3.f, 3.f, 0.f), V(4.f, 3.f, 0.f), V(3.f, 4.f, 0.f)},           // 1: beside it, culled
        {V(1.00001f, 0.2f, 0.f), V(2.f, 0.2f, 0.f), V(2.f, 0.8f, 0.f)},   // 2: 1e-5 beyond x = 1, inside the margin (2e-4 of the extent 1), kept
        {V(1.01f, 0.2f, 0.f), V(2.f, 0.2f, 0.f), V(2.f, 0.8f, 0.f)},      // 3: 0.01 beyond, outside the margin, culled
        {V(0.2f, 0.2f, 6.f), V(0.8f, 0.2f, 6.f), V(0.5f, 0.8f, 6.f)},     // 4: behind the origins, culled
        {V(0.2f, 0.2f, -10.f), V(0.8f, 0.2f, -10.f), V(0.5f, 0.8f, -10.f)},  // 5: at t = 15
    });
    // Far distance 8: triangle 5 (t = 15) is beyond every lane's segment; at infinity it is kept.
    CHECK(rt::reached_primitives<Float>(g, bounds, 8.f) == 0b000101u);
    CHECK(rt::reached_primitives<Float>(g, bounds, inf) == 0b100101u);
}

TEST_CASE("Leaf cull: the margin is twice the build's, 2e-4 of the largest extent plus 8e-7 of the largest coordinate", "[trav]") {
    // A box [1, 2] x [-4, 0] x [0, 0]: extent 4, so the base margin is 8e-4; the axes add
    // 8e-7 times 2, 4 and 0.
    rt::Vec3<float> lo(1.f, -4.f, 0.f), hi(2.f, 0.f, 0.f);
    rt::pad_for_cull(lo, hi);
    CHECK(lo.x == Approx(1.f - (8e-4f + 1.6e-6f)).epsilon(1e-6));
    CHECK(hi.x == Approx(2.f + (8e-4f + 1.6e-6f)).epsilon(1e-6));
    CHECK(lo.y == Approx(-4.f - (8e-4f + 3.2e-6f)).epsilon(1e-6));
    CHECK(hi.y == Approx(0.f + (8e-4f + 3.2e-6f)).epsilon(1e-6));
    CHECK(lo.z == Approx(-8e-4f).epsilon(1e-6));
    CHECK(hi.z == Approx(8e-4f).epsilon(1e-6));
}

TEST_CASE("Leaf cull: never culls a triangle that some lane of an ordered packet hits", "[trav]") {
    using K = rt::TriangleKind;
    Rng rng(6404);
    long lane_hits = 0, culled = 0, missed = 0, wrong = 0;
    std::ostringstream first;
    for (int trial = 0; trial < 4000; ++trial) {
        // A packet in one octant, as in the node test above.
        const V centre = rng.in_box(4.f);
        const float spread = rng.chance(0.5) ? 0.05f : 1.f;
        const V main = rng.unit();
        const float sx = main.x < 0 ? -1.f : 1.f, sy = main.y < 0 ? -1.f : 1.f, sz = main.z < 0 ? -1.f : 1.f;
        float ox[lanes], oy[lanes], oz[lanes], dx[lanes], dy[lanes], dz[lanes], tmin[lanes], tfar[lanes];
        const float dir_spread = rng.chance(0.5) ? 0.02f : 0.5f;
        for (int l = 0; l < lanes; ++l) {
            const V o = centre + rng.in_box(spread);
            ox[l] = o.x, oy[l] = o.y, oz[l] = o.z;
            const auto comp = [&](float m, float s) {
                if (s > 0.f && rng.chance(0.05)) return 0.f;
                return s * std::fabs(m + rng.uniform(-dir_spread, dir_spread));
            };
            dx[l] = comp(main.x, sx), dy[l] = comp(main.y, sy), dz[l] = comp(main.z, sz);
            tmin[l] = rng.chance(0.7) ? 0.f : rng.uniform(0.f, 2.f);
            tfar[l] = rng.chance(0.3) ? inf : tmin[l] + rng.uniform(0.f, 8.f);
        }
        const rt::Ray<Float> ray = packet_of(ox, oy, oz, dx, dy, dz, tmin);
        const Float t_far = lanes_of(tfar);
        const rt::Vec3<Float> inv = rt::safe_inverse(ray.dir);
        const std::uint32_t live_bits = rng.chance(0.3) ? std::uint32_t(rng.integer(1, (1 << lanes) - 1)) : (1u << lanes) - 1;
        const rt::simd::Mask<Float> live = rt::simd::from_bitmask<Float>(live_bits);
        const rt::WideBvh empty_tree;
        int near_row[3] = {0, 0, 0};
        REQUIRE(rt::plan_packet(empty_tree, ray, inv, live, near_row) == rt::PacketPlan::ordered);
        rt::PacketBounds bounds{};
        REQUIRE(rt::bound_packet(ray, inv, live, near_row, bounds));
        // Triangles near a point on some lane's ray, at t around its segment's ends: grazing
        // hits (a vertex on the ray) and near misses.
        rt::LeafGroup<K> g{};
        const int count = rng.integer(1, rt::group_lanes);
        for (int k = 0; k < count; ++k) {
            const int l = rng.integer(0, lanes - 1);
            const float t_end = std::isinf(tfar[l]) ? tmin[l] + 10.f : tfar[l];
            const float t = rng.chance(0.3) ? (rng.chance(0.5) ? t_end : tmin[l]) * (1.f + rng.uniform(-1e-3f, 1e-3f))
                                            : rng.uniform(tmin[l] - 1.f, t_end + 1.f);
            const V p = V(ox[l], oy[l], oz[l]) + V(dx[l], dy[l], dz[l]) * t;
            const float size = rng.chance(0.5) ? 0.01f : 0.5f;
            V v[3] = {p + rng.in_box(size), p + rng.in_box(size), p + rng.in_box(size)};
            if (rng.chance(0.3)) v[rng.integer(0, 2)] = p;  // a vertex on the ray
            for (int vi = 0; vi < 3; ++vi) {
                g.v[3 * vi + 0][k] = v[vi].x, g.v[3 * vi + 1][k] = v[vi].y, g.v[3 * vi + 2][k] = v[vi].z;
            }
            g.id[k] = k;
        }
        g.count = count;
        rt::pad_group(g);
        const std::uint32_t kept = rt::reached_primitives<Float>(g, bounds, rt::lane_max<Float>(t_far, live));
        if (kept >> count) ++wrong, first << "trial " << trial << ": a bit past the group's count\n";
        const auto packet = rt::KindTests<K>::packet(ray);
        // Hits within (t_min, t_far]: occludes' segment ends just past t_far.
        float tmax[lanes];
        for (int l = 0; l < lanes; ++l) tmax[l] = std::nextafter(tfar[l], inf);
        for (int k = 0; k < count; ++k) {
            const std::uint32_t hit =
                rt::simd::bitmask(rt::occludes(rt::KindTests<K>::in_group(g, k), packet, lanes_of(tmax), live));
            lane_hits += hit != 0;
            if (hit == 0) ++missed;
            if (hit == 0 && !((kept >> k) & 1u)) ++culled;
            if (hit != 0 && !((kept >> k) & 1u) && wrong++ < 4)
                first << "trial " << trial << ": primitive " << k << " culled, lanes " << hit << " hit it\n";
        }
    }
    INFO(lane_hits << " triangles hit by some lane, " << missed << " by none, " << culled << " of those culled; first problems:\n"
                   << first.str());
    CHECK(wrong == 0);
    CHECK(lane_hits > 1000);  // the cases do hit
    CHECK(culled > missed / 4);  // and the cull does cull
}

TEST_CASE("Leaf cull: the terrain of the traversal cases is deep enough for the packet bounds", "[trav]") {
    // So those cases run the bounded walk and its leaf cull (bvh/packet_plan.h).
    rt::Scene scene = terrain(48);
    const rt::SceneData data = rt::make_scene_data(scene);
    CHECK(data.wide.nodes.size() >= rt::packet_bounds_min_nodes);
}

namespace {

using rt::simd::Isa;
constexpr Isa all_isas[] = {Isa::scalar, Isa::sse42, Isa::avx2, Isa::avx512};

/// The seven input columns of the packet_bounds probe (origin x y z, direction x y z, t_min), 16
/// lanes each (the widest ISA), and the pointers to them it takes.
struct PacketColumns {
    std::array<AlignedArray<float>, 7> col;
    const float* in[7];
    PacketColumns() {
        for (int i = 0; i < 7; ++i) {
            col[std::size_t(i)] = AlignedArray<float>(16);
            in[i] = col[std::size_t(i)].data();
        }
    }
    PacketColumns(const PacketColumns&) = delete;
    PacketColumns& operator=(const PacketColumns&) = delete;
};

}  // namespace

TEST_CASE("lane_max_16 gives each row's largest lane at every ISA", "[trav][simd]") {
    for (Isa isa : all_isas) {
        if (!rt::simd::cpu_supports(isa)) continue;
        INFO(rt::simd::isa_name(isa));
        const auto& kernels = rt::probe_kernels(isa);
        const int w = kernels.lanes;
        AlignedArray<float> rows(std::size_t(16 * w));
        alignas(64) float out[16];
        // By hand: lane k of row n is n - (k - n % w)^2, so row n's largest lane is n % w, and it is n.
        for (int n = 0; n < 16; ++n)
            for (int k = 0; k < w; ++k) rows[std::size_t(n * w + k)] = float(n - (k - n % w) * (k - n % w));
        kernels.lane_max_16(rows.data(), out);
        for (int n = 0; n < 16; ++n) {
            CAPTURE(n);
            CHECK(out[n] == float(n));
        }
        // Infinities, signed zeros, denormals and negative rows, against a loop over the lanes.
        Rng rng(1610);
        const float specials[] = {inf, -inf, 0.f, -0.f, 1e-45f, -1e-45f, 3.4e38f, -3.4e38f};
        int bad = 0;
        for (int trial = 0; trial < 2000; ++trial) {
            for (int i = 0; i < 16 * w; ++i) {
                const int pick = rng.integer(0, 11);
                rows[std::size_t(i)] = pick < 8 ? specials[pick] : rng.uniform(-100.f, 100.f) * (pick == 8 ? -1.f : 1.f);
            }
            kernels.lane_max_16(rows.data(), out);
            for (int n = 0; n < 16; ++n) {
                float m = -inf;
                for (int k = 0; k < w; ++k) m = std::max(m, rows[std::size_t(n * w + k)]);
                // == : of two equal lanes (-0 and +0) either may come out
                if (!(out[n] == m) && bad++ < 3) {
                    UNSCOPED_INFO("trial " << trial << " row " << n << ": " << out[n] << " against " << m);
                }
            }
        }
        CHECK(bad == 0);
    }
}

TEST_CASE("bound_packet: the live lanes' least and greatest origin, reciprocal direction and t_min at every ISA", "[trav]") {
    for (Isa isa : all_isas) {
        if (!rt::simd::cpu_supports(isa)) continue;
        INFO(rt::simd::isa_name(isa));
        const auto& kernels = rt::probe_kernels(isa);
        const int w = kernels.lanes;
        PacketColumns cols;
        auto& col = cols.col;
        const float* const* in = cols.in;
        const int near_row[3] = {0, rt::wide_arity, 0};  // x and z positive, y negative
        // Lane k: origin (k, -k, 2), direction (0.5 or 0.25 for even or odd k, -0.25, 2), t_min (k + 1) / 1024.
        for (int k = 0; k < w; ++k) {
            col[0][std::size_t(k)] = float(k), col[1][std::size_t(k)] = -float(k), col[2][std::size_t(k)] = 2.f;
            col[3][std::size_t(k)] = k % 2 == 0 ? 0.5f : 0.25f, col[4][std::size_t(k)] = -0.25f, col[5][std::size_t(k)] = 2.f;
            col[6][std::size_t(k)] = float(k + 1) / 1024.f;
        }
        // Every lane but lane 0 (at width 1, lane 0 alone): by hand, x in [1, w - 1] (the near
        // bound is the greatest, the direction being positive), y in [1 - w, -1] (near: the
        // least), z = 2; 1/dx in [2, 4] (both even and odd lanes live), 1/dy = -4, 1/dz = 0.5;
        // t_min 2/1024 (lane 1's).
        const std::uint32_t live = w == 1 ? 1u : ((1u << w) - 1) & ~1u;
        const float lo = w == 1 ? 0.f : 1.f, hi = float(w - 1);
        float out[13];
        REQUIRE(kernels.packet_bounds(in, live, near_row, out));
        CHECK(out[0] == hi);    // o_near.x
        CHECK(out[1] == -hi);   // o_near.y
        CHECK(out[2] == 2.f);
        CHECK(out[3] == lo);    // o_far.x
        CHECK(out[4] == -lo);   // o_far.y
        CHECK(out[5] == 2.f);
        CHECK(out[6] == 2.f);   // inv_lo.x
        CHECK(out[7] == -4.f);  // inv_lo.y
        CHECK(out[8] == 0.5f);
        CHECK(out[9] == (w == 1 ? 2.f : 4.f));  // inv_hi.x
        CHECK(out[10] == -4.f);
        CHECK(out[11] == 0.5f);
        CHECK(out[12] == (w == 1 ? 1.f : 2.f) / 1024.f);
        // A NaN or infinite origin in a live lane: no bounds; in a lane that is not live: ignored.
        if (w > 1) {
            col[0][0] = std::numeric_limits<float>::quiet_NaN();
            CHECK(kernels.packet_bounds(in, live, near_row, out));
            CHECK(out[3] == 1.f);
            col[0][1] = inf;
            CHECK_FALSE(kernels.packet_bounds(in, live, near_row, out));
            col[0][1] = std::numeric_limits<float>::quiet_NaN();
            CHECK_FALSE(kernels.packet_bounds(in, live, near_row, out));
            col[0][0] = 0.f, col[0][1] = 1.f;
            // A NaN t_min counts as -inf (lane_min's rule), which is not NaN: the bounds stand.
            col[6][1] = std::numeric_limits<float>::quiet_NaN();
            CHECK(kernels.packet_bounds(in, live, near_row, out));
            CHECK(out[12] == -inf);
            col[6][1] = 2.f / 1024.f;
        }
    }
}

TEST_CASE("bound_packet equals lane_min and lane_max of each quantity on random packets at every ISA", "[trav]") {
    Rng rng(1611);
    for (Isa isa : all_isas) {
        if (!rt::simd::cpu_supports(isa)) continue;
        INFO(rt::simd::isa_name(isa));
        const auto& kernels = rt::probe_kernels(isa);
        const int w = kernels.lanes;
        PacketColumns cols;
        auto& col = cols.col;
        const float* const* in = cols.in;
        int bad = 0, finite_packets = 0;
        std::ostringstream first;
        for (int trial = 0; trial < 4000; ++trial) {
            const std::uint32_t live = std::uint32_t(rng.integer(1, (1 << w) - 1));
            int near_row[3];
            for (int a = 0; a < 3; ++a) near_row[a] = rng.integer(0, 1) * rt::wide_arity;
            for (int k = 0; k < w; ++k) {
                for (int a = 0; a < 3; ++a) {
                    const float sign = near_row[a] == 0 ? 1.f : -1.f;
                    const int pick = rng.integer(0, 40);
                    // Mostly ordinary values; now and then a zero of either sign, a tiny or a huge direction.
                    col[std::size_t(a)][std::size_t(k)] = pick == 0 ? -0.f : pick == 1 ? 0.f : rng.uniform(-50.f, 50.f);
                    col[std::size_t(3 + a)][std::size_t(k)] =
                        sign * (pick == 2 ? 1e-39f : pick == 3 ? 0.f : rng.uniform(1e-3f, 1.f));
                }
                col[6][std::size_t(k)] = rng.integer(0, 3) == 0 ? 0.f : rng.uniform(0.f, 1e-3f);
            }
            float out[13];
            const bool finite = kernels.packet_bounds(in, live, near_row, out);
            // The expected values by the definition: over the live lanes, per quantity.
            float lo[7], hi[7];
            for (int i = 0; i < 7; ++i) lo[i] = inf, hi[i] = -inf;
            for (int k = 0; k < w; ++k) {
                if (!((live >> k) & 1u)) continue;
                float q[7];
                const V d{col[3][std::size_t(k)], col[4][std::size_t(k)], col[5][std::size_t(k)]};
                const V iv = rt::safe_inverse(d);
                q[0] = col[0][std::size_t(k)], q[1] = col[1][std::size_t(k)], q[2] = col[2][std::size_t(k)];
                q[3] = iv.x, q[4] = iv.y, q[5] = iv.z, q[6] = col[6][std::size_t(k)];
                for (int i = 0; i < 7; ++i) lo[i] = std::min(lo[i], q[i]), hi[i] = std::max(hi[i], q[i]);
            }
            float expected[13];
            for (int a = 0; a < 3; ++a) {
                expected[a] = near_row[a] == 0 ? hi[a] : lo[a];
                expected[3 + a] = near_row[a] == 0 ? lo[a] : hi[a];
                expected[6 + a] = lo[3 + a];
                expected[9 + a] = hi[3 + a];
            }
            expected[12] = lo[6];
            finite_packets += finite;
            bool same = finite;  // every value here is finite
            for (int i = 0; i < 13; ++i) same = same && out[i] == expected[i];
            if (!same && bad++ < 3) {
                first << "trial " << trial << " live " << live << ":";
                for (int i = 0; i < 13; ++i) first << ' ' << out[i] << '/' << expected[i];
                first << '\n';
            }
        }
        INFO(first.str());
        CHECK(bad == 0);
        CHECK(finite_packets == 4000);
    }
}

TEST_CASE("lane_spreads: max - min over the active lanes of six values, NaN lanes left out", "[trav]") {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float v[6][lanes] = {{1.f, -2.f, nan, 5.f},     // lanes 0-2 active: 1 - (-2) = 3
                               {nan, nan, nan, 7.f},      // NaN in every active lane: -inf
                               {-0.f, 0.f, -0.f, 9.f},    // 0
                               {inf, 1.f, 2.f, 3.f},      // inf - 1 = inf
                               {0.25f, 0.5f, 0.75f, 9.f}, // 0.75 - 0.25 = 0.5
                               {-4.f, -8.f, -1.f, 9.f}};  // -1 - (-8) = 7
    const Float x[6] = {lanes_of(v[0]), lanes_of(v[1]), lanes_of(v[2]), lanes_of(v[3]), lanes_of(v[4]), lanes_of(v[5])};
    float spread[6];
    rt::lane_spreads<Float>({&x[0], &x[1], &x[2], &x[3], &x[4], &x[5]}, rt::simd::first_lanes<Float>(3), spread);
    CHECK(spread[0] == 3.f);
    CHECK(spread[1] == -inf);
    CHECK(spread[2] == 0.f);
    CHECK(spread[3] == inf);
    CHECK(spread[4] == 0.5f);
    CHECK(spread[5] == 7.f);
    // No active lane: every spread is -inf - inf = -inf.
    rt::lane_spreads<Float>({&x[0], &x[1], &x[2], &x[3], &x[4], &x[5]}, rt::simd::Mask<Float>(false), spread);
    for (float s : spread) CHECK(s == -inf);
}

// The one-ray walk of an incoherent packet takes each lane's reciprocal direction from the
// packet's safe_inverse (bvh/traverse.h, bvh_query): the node ray it builds must be the one
// prepare_node_ray makes from that lane alone, bit for bit.
TEST_CASE("node_ray_of with a packet's reciprocal lanes equals prepare_node_ray", "[trav]") {
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    constexpr float inf = std::numeric_limits<float>::infinity();
    // Per lane (x, y, z): 1/2 = 0.5, 1/-0.5 = -2; 0 and -0 become +1e38 (the sign test is c < 0);
    // a denormal 1e-39 is below 1e-38, so +-1e38 by its sign; 1/inf = 0, 1/-inf = -0.
    const std::array<float, 4> dx{2.f, 0.f, 1e-39f, inf}, dy{-0.5f, -0.f, -1e-39f, -inf}, dz{0.f, 4.f, -8.f, nan};
    rt::Ray<Float> packet;
    packet.org = {Float(1.f), Float(-2.f), Float(3.f)};
    packet.dir = {Float::load_unaligned(dx.data()), Float::load_unaligned(dy.data()), Float::load_unaligned(dz.data())};
    packet.t_min = Float(0.25f);
    const rt::Vec3<Float> inv = rt::safe_inverse(packet.dir);
    alignas(16) float ix[4], iy[4], iz[4];
    inv.x.store_aligned(ix), inv.y.store_aligned(iy), inv.z.store_aligned(iz);
    const std::array<float, 4> want_x{0.5f, 1e38f, 1e38f, 0.f}, want_y{-2.f, 1e38f, -1e38f, -0.f},
        want_z{1e38f, 0.25f, -0.125f, nan};
    const std::array<int, 4> row_x{0, 0, 0, 0}, row_y{8, 0, 8, 0}, row_z{0, 0, 8, 0};
    const auto bits = [](float f) { std::uint32_t u; std::memcpy(&u, &f, 4); return u; };
    for (int k = 0; k < 4; ++k) {
        CAPTURE(k);
        rt::Ray<float> r;
        r.org = {1.f, -2.f, 3.f};
        r.dir = {dx[std::size_t(k)], dy[std::size_t(k)], dz[std::size_t(k)]};
        r.t_min = 0.25f;
        const rt::NodeRay a = rt::node_ray_of(r.org, {ix[k], iy[k], iz[k]}, r.t_min);
        const rt::NodeRay b = rt::prepare_node_ray(r);
        const float want[3] = {want_x[std::size_t(k)], want_y[std::size_t(k)], want_z[std::size_t(k)]};
        const int rows[3] = {row_x[std::size_t(k)], row_y[std::size_t(k)], row_z[std::size_t(k)]};
        for (int i = 0; i < 3; ++i) {
            CAPTURE(i);
            CHECK(bits(a.org[i]) == bits(b.org[i]));
            CHECK(bits(a.inv[i]) == bits(b.inv[i]));
            if (std::isnan(want[i])) CHECK(std::isnan(a.inv[i]));
            else CHECK(bits(a.inv[i]) == bits(want[i]));
            CHECK(a.near_row[i] == b.near_row[i]);
            CHECK(a.near_row[i] == rows[i]);
        }
        CHECK(bits(a.t_min) == bits(0.25f));
    }
}
