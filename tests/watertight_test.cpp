// Watertight ray/triangle intersection (Woop, Benthin, Wald 2013): rays from inside closed meshes (icosphere, cube) never escape through vertices or edges, at every width.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/vec3.h"
#include "geometry/triangle.h"
#include "probes/probes.h"
#include "render/intersect.h"
#include "render/scene_data.h"
#include "scene/append_triangle.h"
#include "scene/scene.h"
#include "simd/aligned.h"
#include "test_util.h"

namespace {

using rt::simd::AlignedArray;
using rt::simd::Isa;
using V = rt::Vec3<float>;

constexpr float inf = std::numeric_limits<float>::infinity();

std::string show(float f) { return rt::test::describe(f); }
std::string show(const V& v) { return "(" + show(v.x) + ", " + show(v.y) + ", " + show(v.z) + ")"; }

/// An indexed triangle mesh: vertices are shared exactly between the faces that use them.
struct Mesh {
    std::vector<V> vertices;
    std::vector<std::array<int, 3>> faces;

    /// Every undirected edge once, as (lower index, higher index).
    [[nodiscard]] std::vector<std::pair<int, int>> edges() const {
        std::vector<std::pair<int, int>> out;
        for (const auto& f : faces)
            for (int k = 0; k < 3; ++k) out.emplace_back(std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3]));
        std::sort(out.begin(), out.end());
        out.erase(std::unique(out.begin(), out.end()), out.end());
        return out;
    }
};

/// A unit icosahedron subdivided `levels` times (each face into four, midpoints pushed onto the
/// sphere), then scaled by `radius` and moved to `center`, all in float. Faces wind outward.
Mesh icosphere(int levels, float radius, const V& center) {
    const float p = (1.f + std::sqrt(5.f)) / 2.f;
    std::vector<V> unit = {V(-1, p, 0), V(1, p, 0), V(-1, -p, 0), V(1, -p, 0), V(0, -1, p), V(0, 1, p),
                           V(0, -1, -p), V(0, 1, -p), V(p, 0, -1), V(p, 0, 1), V(-p, 0, -1), V(-p, 0, 1)};
    for (V& v : unit) v = rt::normalize(v);
    std::vector<std::array<int, 3>> faces = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                             {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                             {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                             {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
    for (int level = 0; level < levels; ++level) {
        std::map<std::pair<int, int>, int> midpoint;
        const auto mid = [&](int a, int b) {
            const std::pair<int, int> key(std::min(a, b), std::max(a, b));
            const auto it = midpoint.find(key);
            if (it != midpoint.end()) return it->second;
            unit.push_back(rt::normalize((unit[std::size_t(a)] + unit[std::size_t(b)]) * 0.5f));
            const int id = int(unit.size()) - 1;
            midpoint.emplace(key, id);
            return id;
        };
        std::vector<std::array<int, 3>> next;
        for (const auto& f : faces) {
            const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
            next.push_back({f[0], ab, ca});
            next.push_back({f[1], bc, ab});
            next.push_back({f[2], ca, bc});
            next.push_back({ab, bc, ca});
        }
        faces = std::move(next);
    }
    Mesh m;
    for (const V& u : unit) m.vertices.push_back(center + u * radius);
    m.faces = std::move(faces);
    return m;
}

/// The 12 triangles of the box center +- half, wound outward; each face split along a diagonal.
Mesh cube(const V& center, float half) {
    Mesh m;
    for (int i = 0; i < 8; ++i)
        m.vertices.push_back(center + V((i & 1) ? half : -half, (i & 2) ? half : -half, (i & 4) ? half : -half));
    // Quads (outward, counter-clockwise seen from outside), vertex bits: x = 1, y = 2, z = 4.
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
        m.faces.push_back({q[0], q[1], q[2]});
        m.faces.push_back({q[0], q[2], q[3]});
    }
    return m;
}

/// A scene holding `mesh` (through the loader's append_triangle, which computes the normals).
rt::Scene scene_of(const Mesh& mesh) {
    rt::Scene scene =
        rt::test::grey_scene("<watertight_test>", rt::CameraSpec{{0, 0, 10}, {0, 0, 0}, {0, 1, 0}, 45.f, 16, 16});
    int rejected = 0;
    for (const auto& f : mesh.faces) {
        const V a = mesh.vertices[std::size_t(f[0])], b = mesh.vertices[std::size_t(f[1])],
                c = mesh.vertices[std::size_t(f[2])];
        const rt::TriangleShape shape = rt::append_triangle(scene.triangles, rt::Float3{a.x, a.y, a.z},
                                                            rt::Float3{b.x, b.y, b.z}, rt::Float3{c.x, c.y, c.z}, 0);
        rejected += shape == rt::TriangleShape::ok ? 0 : 1;
    }
    REQUIRE(rejected == 0);  // a skipped face would open the mesh
    return scene;
}

/// Checks that the mesh is closed: every edge is shared by exactly two faces, in opposite directions.
void require_closed(const Mesh& mesh) {
    std::map<std::pair<int, int>, int> directed;
    for (const auto& f : mesh.faces)
        for (int k = 0; k < 3; ++k) ++directed[{f[k], f[(k + 1) % 3]}];
    int bad = 0;
    for (const auto& [e, n] : directed)
        if (n != 1 || directed.count({e.second, e.first}) != 1) ++bad;
    REQUIRE(bad == 0);
}

/// Rays from one origin, each labelled with what it aims at.
enum class Aim { vertex, edge_midpoint, edge_point, face_point, random };
const char* aim_name(Aim a) {
    switch (a) {
        case Aim::vertex: return "through a vertex";
        case Aim::edge_midpoint: return "through an edge midpoint";
        case Aim::edge_point: return "through a random point on an edge";
        case Aim::face_point: return "through a point inside a face";
        case Aim::random: return "random direction";
    }
    return "?";
}

struct Rays {
    std::vector<V> org, dir;
    std::vector<Aim> aim;
    void add(const V& o, const V& target, Aim a) {
        const V d = target - o;
        if (!(rt::dot(d, d) > 0.f)) return;
        org.push_back(o);
        dir.push_back(rt::normalize(d));
        aim.push_back(a);
    }
    [[nodiscard]] int size() const { return int(org.size()); }
    [[nodiscard]] rt::Ray<float> ray(int i) const {
        rt::Ray<float> r;
        r.org = org[std::size_t(i)];
        r.dir = dir[std::size_t(i)];
        r.t_min = 0.f;
        return r;
    }
};

/// From each origin: through every vertex, every edge midpoint, `per_edge` random points on
/// every edge (a + s (b - a)), and `random` random directions.
Rays rays_from(const Mesh& mesh, const std::vector<V>& origins, int per_edge, int random, std::uint32_t seed) {
    std::mt19937 gen(seed);
    std::uniform_real_distribution<float> s01(0.f, 1.f);
    std::normal_distribution<float> g(0.f, 1.f);
    const auto edges = mesh.edges();
    Rays rays;
    for (const V& o : origins) {
        for (const V& v : mesh.vertices) rays.add(o, v, Aim::vertex);
        for (const auto& [i, j] : edges) {
            const V a = mesh.vertices[std::size_t(i)], b = mesh.vertices[std::size_t(j)];
            rays.add(o, (a + b) * 0.5f, Aim::edge_midpoint);
            for (int k = 0; k < per_edge; ++k) {
                const float s = s01(gen);
                rays.add(o, a + (b - a) * s, Aim::edge_point);
            }
        }
        for (int k = 0; k < random; ++k) {
            const float x = g(gen), y = g(gen), z = g(gen);
            rays.add(o, o + V(x, y, z), Aim::random);
        }
    }
    return rays;
}

/// Escapes (no hit) per aim; the first few escaping rays for the report.
struct Escapes {
    std::map<Aim, int> count, total;
    std::string examples;
    int shown = 0;
    [[nodiscard]] int all() const {
        int n = 0;
        for (const auto& [a, c] : count) n += c;
        return n;
    }
    void record(const Rays& rays, int i, bool escaped) {
        const Aim a = rays.aim[std::size_t(i)];
        ++total[a];
        if (!escaped) return;
        ++count[a];
        if (shown++ < 6) {
            std::ostringstream o;
            o << "  ray " << i << " (" << aim_name(a) << "): org " << show(rays.org[std::size_t(i)]) << " dir "
              << show(rays.dir[std::size_t(i)]) << "\n";
            examples += o.str();
        }
    }
    [[nodiscard]] std::string summary() const {
        std::ostringstream o;
        for (Aim a : {Aim::vertex, Aim::edge_midpoint, Aim::edge_point, Aim::face_point, Aim::random}) {
            const auto c = count.find(a);
            const auto t = total.find(a);
            o << "  " << aim_name(a) << ": " << (c == count.end() ? 0 : c->second) << " of "
              << (t == total.end() ? 0 : t->second) << " escape\n";
        }
        return o.str() + examples;
    }
};

std::vector<Isa> isas_to_check() {
    std::vector<Isa> isas = {Isa::scalar};
    for (Isa isa : rt::test::runnable_simd_isas()) isas.push_back(isa);
    return isas;
}

/// Casts every ray at width 1 through the BVH (intersect_closest and occluded with t_max =
/// infinity: the shadow-ray view) and through every ISA's closest_hits and any_hits, and checks
/// that none escapes the closed mesh. A ray that escapes through the BVH is cast again by brute
/// force, to tell a leak of the triangle test itself from a box the BVH culled wrongly (a ray
/// that the BVH hits is hit by brute force too, so brute force needs no other rays).
void check_no_escapes(const std::string& name, const Mesh& mesh, const Rays& rays) {
    const rt::Scene scene = scene_of(mesh);
    const rt::SceneData data = rt::make_scene_data(scene);
    const int n = rays.size();
    const std::size_t count = std::size_t(n);
    INFO(name << ": " << mesh.faces.size() << " triangles, " << mesh.vertices.size() << " vertices, " << n << " rays");

    Escapes brute, bvh, shadow;
    for (int i = 0; i < n; ++i) {
        const rt::Ray<float> r = rays.ray(i);
        const bool escaped = rt::intersect_closest<float>(data, r, true).prim == rt::no_hit;
        bvh.record(rays, i, escaped);
        brute.record(rays, i, escaped && rt::brute_force_closest<float>(data, r, true).prim == rt::no_hit);
        shadow.record(rays, i, !rt::occluded<float>(data, r, inf, true));
    }
    {
        INFO("intersect_closest<float> (through the BVH):\n" << bvh.summary());
        INFO("of those, brute_force_closest<float> (the triangle test alone):\n" << brute.summary());
        CHECK(bvh.all() == 0);
    }
    {
        INFO("occluded<float> with t_max = inf:\n" << shadow.summary());
        CHECK(shadow.all() == 0);
    }

    AlignedArray<float> ox(count), oy(count), oz(count), dx(count), dy(count), dz(count), t_max(count);
    AlignedArray<std::int32_t> active(count);
    for (std::size_t i = 0; i < count; ++i) {
        ox[i] = rays.org[i].x;
        oy[i] = rays.org[i].y;
        oz[i] = rays.org[i].z;
        dx[i] = rays.dir[i].x;
        dy[i] = rays.dir[i].y;
        dz[i] = rays.dir[i].z;
        t_max[i] = inf;
        active[i] = 1;
    }
    const rt::ProbeRays probe{ox.data(), oy.data(), oz.data(), dx.data(), dy.data(), dz.data(), n};
    for (Isa isa : isas_to_check()) {
        const rt::ProbeKernels& k = rt::probe_kernels(isa);
        AlignedArray<float> t(count);
        AlignedArray<std::int32_t> prim(count), occluded(count);
        for (std::size_t i = 0; i < count; ++i) {
            t[i] = inf;
            prim[i] = rt::no_hit;
        }
        k.closest_hits(data, probe, active.data(), rt::ProbeHits{t.data(), prim.data()});
        k.any_hits(data, probe, t_max.data(), active.data(), occluded.data());
        Escapes closest, any;
        for (int i = 0; i < n; ++i) {
            closest.record(rays, i, prim[std::size_t(i)] == rt::no_hit);
            any.record(rays, i, occluded[std::size_t(i)] != 1);
        }
        INFO(rt::simd::isa_name(isa) << " closest_hits:\n" << closest.summary());
        INFO(rt::simd::isa_name(isa) << " any_hits:\n" << any.summary());
        CHECK(closest.all() == 0);
        CHECK(any.all() == 0);
    }
}

}  // namespace

TEST_CASE("Rays from inside a closed icosphere never escape", "[watertight]") {
    struct Spec {
        int levels;
        float radius;
        V center;
    };
    // The unit sphere at the origin, and one of awkward size and position (coordinates that are
    // not symmetric in float, so neighbours round differently).
    const Spec specs[] = {{3, 1.f, V(0, 0, 0)}, {4, 1.f, V(0, 0, 0)}, {4, 7.3f, V(1.37f, -20.11f, 5.03f)}};
    std::uint32_t seed = 1;
    for (const Spec& s : specs) {
        const Mesh mesh = icosphere(s.levels, s.radius, s.center);
        require_closed(mesh);
        const std::vector<V> origins = {s.center, s.center + V(0.3f, -0.2f, 0.1f) * s.radius,
                                        s.center + V(-0.55f, 0.4f, -0.3f) * s.radius,
                                        s.center + V(0.05f, 0.9f, -0.2f) * s.radius};
        const Rays rays = rays_from(mesh, origins, 2, 5000, ++seed);
        check_no_escapes("icosphere level " + std::to_string(s.levels) + " radius " + std::to_string(s.radius), mesh,
                         rays);
    }
}

TEST_CASE("Rays from inside a closed cube never escape through its edges and corners", "[watertight]") {
    struct Spec {
        V center;
        float half;
    };
    const Spec specs[] = {{V(0, 0, 0), 1.f}, {V(0.3f, 7.1f, -2.9f), 1.7f}, {V(-1000.25f, 333.3f, 0.1f), 0.37f}};
    std::uint32_t seed = 100;
    for (const Spec& s : specs) {
        const Mesh mesh = cube(s.center, s.half);
        require_closed(mesh);
        REQUIRE(mesh.edges().size() == 18);  // 12 cube edges and 6 face diagonals
        const std::vector<V> origins = {s.center, s.center + V(0.3f, -0.2f, 0.1f) * s.half,
                                        s.center + V(-0.7f, 0.6f, -0.45f) * s.half,
                                        s.center + V(0.9f, 0.9f, 0.9f) * s.half,
                                        s.center + V(0.f, 0.f, 0.5f) * s.half};  // on the axis: axis-aligned rays to face centres
        const Rays rays = rays_from(mesh, origins, 400, 5000, ++seed);
        std::ostringstream name;
        name << "cube at " << show(s.center) << " half " << s.half;
        check_no_escapes(name.str(), mesh, rays);
    }
}

// A closed mesh may hold slivers: long, thin triangles that face the ray squarely (CAD output,
// T-junction repair). A test that drops hits whose det is small relative to the size of the
// sheared vertices (meant for triangles seen edge-on) also drops these, and the ray leaks
// through the sliver: no neighbour covers it. Here one face of a cube is split by a vertex M
// just off its diagonal, making the sliver (v0, v3, M) of width `width` and length 2 sqrt 2.
// Woop et al.'s test without such a guard (as at 7b30f71) lets none of these rays escape.
TEST_CASE("Rays into a sliver of a closed cube never escape", "[watertight]") {
    std::uint32_t seed = 300;
    for (const float width : {1e-3f, 1e-5f, 2e-6f, 5e-7f}) {
        Mesh mesh = cube(V(0, 0, 0), 1.f);
        // Face z = -1 is (0, 2, 3) + (0, 3, 1); (0, 3, 1) becomes (0, 3, M) + (M, 3, 1) + (0, M, 1).
        mesh.faces.erase(mesh.faces.begin() + 1);
        const float off = width / std::sqrt(2.f);
        mesh.vertices.push_back(V(0.2f + off, 0.2f - off, -1.f));  // the diagonal is x = y
        mesh.faces.push_back({0, 3, 8});
        mesh.faces.push_back({8, 3, 1});
        mesh.faces.push_back({0, 8, 1});
        require_closed(mesh);
        std::mt19937 gen(++seed);
        std::uniform_real_distribution<float> s01(0.f, 1.f);
        const V a = mesh.vertices[0], b = mesh.vertices[3], m = mesh.vertices[8];
        Rays rays;
        for (const V& o : {V(0.1f, 0.2f, 0.3f), V(-0.5f, 0.7f, 0.f), V(0.f, 0.f, 0.f)}) {
            for (int k = 0; k < 3000; ++k) {  // points inside the sliver
                float beta = s01(gen), gamma = s01(gen);
                if (beta + gamma > 1.f) {
                    beta = 1.f - beta;
                    gamma = 1.f - gamma;
                }
                rays.add(o, a + (b - a) * beta + (m - a) * gamma, Aim::face_point);
            }
            rays.add(o, m, Aim::vertex);
            for (int k = 0; k < 200; ++k) {
                const float s = s01(gen);
                rays.add(o, a + (m - a) * s, Aim::edge_point);
                rays.add(o, m + (b - m) * s, Aim::edge_point);
                rays.add(o, a + (b - a) * s, Aim::edge_point);
            }
        }
        std::ostringstream name;
        name << "cube with a sliver of width " << width << " (aspect " << width / (2.f * std::sqrt(2.f))
             << ")";
        check_no_escapes(name.str(), mesh, rays);
    }
}

// Woop et al. 2013 recompute U, V and W in double precision when any of them is 0 in float
// (the paper's fallback to double-precision edge tests). Without it (and without any other
// guard) a small triangle far from the ray's origin can have its sheared vertices round to
// collinear with the ray: two edge functions come out exactly 0, and the inclusive sign test
// accepts a point the ray passes hundreds of units away from. Both cases below come from the
// [bvh] soups, where brute force reported them and the BVH (whose boxes the rays miss) did not.
// The |det| > 5e-7 * scale guard rejects them; the double fallback would too, without the
// sliver leak above.
TEST_CASE("The watertight test rejects a tiny far-off triangle whose edge functions round to zero",
          "[watertight]") {
    struct Case {
        V a, b, c, org, dir;
        const char* what;
    };
    const Case cases[] = {
        {V(-15.9752045f, 18.1444321f, -6.97034931f), V(-15.9742584f, 18.1444035f, -6.97059965f),
         V(-15.9750099f, 18.144165f, -6.97049332f), V(-239.728165f, -558.783875f, -252.994385f),
         V(0.966229081f, 0.146484599f, -0.211998701f),
         "kz = x; float U = V = 0, W = -0.015625 (double: -0.0029, 0.0058, -0.0029); closest approach ~620"},
        {V(6.85551834f, 18.7119675f, 6.56004715f), V(6.85583925f, 18.7110672f, 6.55978107f),
         V(6.85481501f, 18.7114429f, 6.56071806f), V(-483.461853f, 432.811371f, 453.37323f), V(-0.f, -1.f, -0.f),
         "kz = y, axis-aligned direction; closest approach ~670"},
    };
    for (const Case& k : cases) {
        INFO(k.what << "\n  triangle " << show(k.a) << " " << show(k.b) << " " << show(k.c) << "\n  ray org "
                    << show(k.org) << " dir " << show(k.dir));
        const rt::TriangleData tri{rt::Float3{k.a.x, k.a.y, k.a.z}, rt::Float3{k.b.x, k.b.y, k.b.z},
                                   rt::Float3{k.c.x, k.c.y, k.c.z}};
        rt::Ray<float> r;
        r.org = k.org;
        r.dir = k.dir;
        r.t_min = 0.f;
        rt::Hit<float> hit;
        const bool hits = rt::intersect(tri, 0, r, hit, true);
        INFO("width 1: hit " << hits << " at t " << show(hit.t));
        CHECK_FALSE(hits);
        CHECK_FALSE(rt::occludes(tri, r, inf, true));
        for (Isa isa : isas_to_check()) {
            AlignedArray<float> ox(1), oy(1), oz(1), dx(1), dy(1), dz(1), t(1);
            AlignedArray<std::int32_t> prim(1), active(1);
            ox[0] = k.org.x, oy[0] = k.org.y, oz[0] = k.org.z;
            dx[0] = k.dir.x, dy[0] = k.dir.y, dz[0] = k.dir.z;
            t[0] = inf;
            prim[0] = rt::no_hit;
            active[0] = 1;
            const rt::ProbeRays rays{ox.data(), oy.data(), oz.data(), dx.data(), dy.data(), dz.data(), 1};
            rt::probe_kernels(isa).triangle_hits(tri.a, tri.b, tri.c, rays, active.data(), rt::ProbeHits{t.data(), prim.data()});
            INFO(rt::simd::isa_name(isa) << " triangle_hits: prim " << prim[0] << " t " << show(t[0]));
            CHECK(prim[0] == rt::no_hit);
        }
    }
}
