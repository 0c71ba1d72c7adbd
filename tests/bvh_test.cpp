// BVH: build invariants (permutation, partition, nested boxes, stats) and traversal equal to brute force, bit for bit, at every width.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bvh/bvh.h"
#include "bvh/wide.h"
#include "core/vec3.h"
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
/// A sanity bound on the binary tree's depth (the wide traversal sizes its stack from the wide
/// tree's depth, on the heap past 256 entries, so no depth overflows it).
constexpr std::size_t max_traversable_depth = 127;

using rt::test::Rng;

std::string show(float f) { return rt::test::describe(f); }
std::string show(const V& v) { return "(" + show(v.x) + ", " + show(v.y) + ", " + show(v.z) + ")"; }

// ---- scenes -------------------------------------------------------------------------------

/// A scene under test: primitives only (one grey material); the camera is never used.
struct TestScene {
    std::string name;
    std::uint32_t seed = 0;
    rt::Scene scene;

    TestScene(std::string n, std::uint32_t s)
        : name(std::move(n)), seed(s),
          scene(rt::test::grey_scene("<bvh_test:" + name + ">",
                                    rt::CameraSpec{{0, 0, 10}, {0, 0, 0}, {0, 1, 0}, 45.f, 16, 16})) {}
    void sphere(const V& c, float r) {
        rt::Spheres& s = scene.spheres;
        s.add(c.x, c.y, c.z, r, 0);
    }
    /// Appends through the loader's own path (zero-area triangles are skipped, as when loading).
    bool triangle(const V& a, const V& b, const V& c) {
        return rt::append_triangle(scene.triangles, rt::Float3{a.x, a.y, a.z}, rt::Float3{b.x, b.y, b.z},
                                   rt::Float3{c.x, c.y, c.z}, 0) == rt::TriangleShape::ok;
    }
    [[nodiscard]] std::size_t spheres() const { return scene.spheres.size(); }
    [[nodiscard]] std::size_t triangles() const { return scene.triangles.size(); }
    [[nodiscard]] std::size_t size() const { return spheres() + triangles(); }
    [[nodiscard]] V tri_vertex(std::size_t j, int k) const {
        const rt::Triangles& t = scene.triangles;
        return k == 0 ? V(t.ax[j], t.ay[j], t.az[j]) : k == 1 ? V(t.bx[j], t.by[j], t.bz[j]) : V(t.cx[j], t.cy[j], t.cz[j]);
    }
    [[nodiscard]] V center(std::size_t i) const {
        return V(scene.spheres.cx[i], scene.spheres.cy[i], scene.spheres.cz[i]);
    }
};

void random_spheres(TestScene& s, Rng& rng, int n, float half, float r_lo, float r_hi) {
    for (int i = 0; i < n; ++i) {
        const V c = rng.in_box(half);
        s.sphere(c, rng.uniform(r_lo, r_hi));
    }
}

/// A triangle soup: ordinary (50%), tiny (10%), huge (0.5%: they overlap everything, so each
/// one costs every ray a test) and axis-aligned (20%) triangles, exact duplicates of earlier
/// ones (same, rotated and reversed vertex order; 19%) and a few blocks of 20 coincident copies.
void random_triangles(TestScene& s, Rng& rng, int n, float half) {
    const std::size_t target = s.triangles() + std::size_t(n);
    while (s.triangles() < target) {
        const int kind = rng.integer(0, 399);
        const V o = rng.in_box(half);
        if (kind < 200) {  // ordinary
            const V b = o + rng.in_box(3.f), c = o + rng.in_box(3.f);
            (void)s.triangle(o, b, c);
        } else if (kind < 240) {  // tiny
            const V b = o + rng.in_box(1e-3f), c = o + rng.in_box(1e-3f);
            (void)s.triangle(o, b, c);
        } else if (kind < 242) {  // huge: spans the whole scene and more
            const V a = rng.in_box(4.f * half), b = rng.in_box(4.f * half), c = rng.in_box(4.f * half);
            (void)s.triangle(a, b, c);
        } else if (kind < 302) {  // axis-aligned: all three vertices in one coordinate plane
            const int axis = rng.integer(0, 2);
            V b = o + rng.in_box(3.f), c = o + rng.in_box(3.f);
            if (axis == 0) b.x = c.x = o.x;
            if (axis == 1) b.y = c.y = o.y;
            if (axis == 2) b.z = c.z = o.z;
            (void)s.triangle(o, b, c);
        } else if (kind < 322) {  // right triangle along two axes
            const float e = rng.uniform(0.1f, 4.f);
            const int axis = rng.integer(0, 2);
            const V u = axis == 0 ? V(e, 0, 0) : axis == 1 ? V(0, e, 0) : V(0, 0, e);
            const V w = axis == 0 ? V(0, e, 0) : axis == 1 ? V(0, 0, e) : V(e, 0, 0);
            (void)s.triangle(o, o + u, o + w);
        } else if (kind < 398 && s.triangles() > 0) {  // an exact duplicate of an earlier triangle
            const std::size_t j = std::size_t(rng.integer(0, int(s.triangles()) - 1));
            const int rot = rng.integer(0, 3);  // 3: reversed orientation
            const V a = s.tri_vertex(j, 0), b = s.tri_vertex(j, 1), c = s.tri_vertex(j, 2);
            if (rot == 0) (void)s.triangle(a, b, c);
            if (rot == 1) (void)s.triangle(b, c, a);
            if (rot == 2) (void)s.triangle(c, a, b);
            if (rot == 3) (void)s.triangle(a, c, b);
        } else if (s.triangles() > 0) {  // many coincident copies of one triangle
            const std::size_t j = std::size_t(rng.integer(0, int(s.triangles()) - 1));
            const V a = s.tri_vertex(j, 0), b = s.tri_vertex(j, 1), c = s.tri_vertex(j, 2);
            for (int k = 0; k < 20 && s.triangles() < target; ++k) (void)s.triangle(a, b, c);
        }
    }
}

// ---- tree invariants ----------------------------------------------------------------------

struct PrimBox {
    float lo[3], hi[3];
};

PrimBox prim_box(const TestScene& s, std::size_t id) {
    PrimBox b;
    if (id < s.spheres()) {
        const float c[3] = {s.scene.spheres.cx[id], s.scene.spheres.cy[id], s.scene.spheres.cz[id]};
        const float r = s.scene.spheres.radius[id];
        for (int a = 0; a < 3; ++a) {
            b.lo[a] = c[a] - r;
            b.hi[a] = c[a] + r;
        }
        return b;
    }
    const std::size_t j = id - s.spheres();
    for (int a = 0; a < 3; ++a) {
        b.lo[a] = inf;
        b.hi[a] = -inf;
    }
    for (int k = 0; k < 3; ++k) {
        const V v = s.tri_vertex(j, k);
        const float p[3] = {v.x, v.y, v.z};
        for (int a = 0; a < 3; ++a) {
            b.lo[a] = std::min(b.lo[a], p[a]);
            b.hi[a] = std::max(b.hi[a], p[a]);
        }
    }
    return b;
}

bool contains(const rt::BvhNode& n, const float lo[3], const float hi[3]) {
    for (int a = 0; a < 3; ++a)
        if (!(n.lo[a] <= lo[a] && hi[a] <= n.hi[a])) return false;
    return true;
}

std::string show_box(const float lo[3], const float hi[3]) {
    std::ostringstream o;
    o << "[" << show(lo[0]) << ", " << show(lo[1]) << ", " << show(lo[2]) << "] .. [" << show(hi[0]) << ", "
      << show(hi[1]) << ", " << show(hi[2]) << "]";
    return o.str();
}

/// Collects problems, keeping the first few messages for the failure report.
struct Problems {
    std::size_t count = 0;
    std::string first;
    void add(const std::string& what) {
        if (count++ < 5) first += what + "\n";
    }
};

/// Checks every structural invariant of `bvh` over the primitives of `s`; returns the leaves'
/// primitive sets (sorted), for comparing trees.
std::set<std::vector<std::int32_t>> check_tree(const rt::Bvh& bvh, const TestScene& s) {
    INFO("scene " << s.name << " (seed " << s.seed << "): " << s.spheres() << " spheres, " << s.triangles()
                  << " triangles, " << bvh.nodes.size() << " nodes");
    std::set<std::vector<std::int32_t>> leaf_sets;
    const std::size_t n = s.size();
    REQUIRE(bvh.prims.size() == n);
    if (n == 0) {
        CHECK(bvh.nodes.empty());
        CHECK(bvh.stats.nodes == 0);
        CHECK(bvh.stats.leaves == 0);
        return leaf_sets;
    }
    REQUIRE(!bvh.nodes.empty());

    Problems p;
    // prims is a permutation of 0 .. n-1.
    std::vector<int> seen(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
        const std::int32_t id = bvh.prims[i];
        if (id < 0 || std::size_t(id) >= n) {
            p.add("prims[" + std::to_string(i) + "] = " + std::to_string(id) + " is out of range");
        } else if (++seen[std::size_t(id)] == 2) {
            p.add("primitive " + std::to_string(id) + " appears twice in prims");
        }
    }
    for (std::size_t id = 0; id < n; ++id)
        if (seen[id] == 0) p.add("primitive " + std::to_string(id) + " is missing from prims");

    // Walk the tree from the root: every node exactly once, leaf ranges partition prims.
    std::vector<int> visits(bvh.nodes.size(), 0), covered(n, 0);
    std::size_t leaves = 0, max_leaf = 0, depth = 0;
    struct Item {
        std::size_t node, depth;
    };
    std::vector<Item> stack{{0, 1}};
    while (!stack.empty()) {
        const Item it = stack.back();
        stack.pop_back();
        const std::string where = "node " + std::to_string(it.node);
        if (++visits[it.node] > 1) {
            p.add(where + " is reached twice");
            continue;
        }
        const rt::BvhNode& node = bvh.nodes[it.node];
        for (int a = 0; a < 3; ++a)
            if (!(node.lo[a] <= node.hi[a]) || !std::isfinite(node.lo[a]) || !std::isfinite(node.hi[a]))
                p.add(where + " has an empty or non-finite box " + show_box(node.lo, node.hi));
        depth = std::max(depth, it.depth);
        if (node.count < 0) {
            p.add(where + " has count " + std::to_string(node.count));
        } else if (node.count == 0) {
            if (node.axis < 0 || node.axis > 2) p.add(where + " has axis " + std::to_string(node.axis));
            const std::size_t c0 = std::size_t(node.first);
            if (node.first <= 0 || c0 + 1 >= bvh.nodes.size()) {
                p.add(where + " has children at " + std::to_string(node.first) + " of " +
                      std::to_string(bvh.nodes.size()));
                continue;
            }
            for (std::size_t c = c0; c <= c0 + 1; ++c) {
                const rt::BvhNode& child = bvh.nodes[c];
                if (!contains(node, child.lo, child.hi))
                    p.add(where + " box " + show_box(node.lo, node.hi) + " does not contain child " + std::to_string(c) +
                          " box " + show_box(child.lo, child.hi));
                stack.push_back({c, it.depth + 1});
            }
        } else {
            ++leaves;
            max_leaf = std::max(max_leaf, std::size_t(node.count));
            if (node.count > 8) p.add(where + " is a leaf of " + std::to_string(node.count) + " > 8 primitives");
            if (node.first < 0 || std::size_t(node.first) + std::size_t(node.count) > n) {
                p.add(where + " has leaf range " + std::to_string(node.first) + " + " + std::to_string(node.count));
                continue;
            }
            std::vector<std::int32_t> set;
            for (int k = 0; k < node.count; ++k) {
                const std::size_t slot = std::size_t(node.first) + std::size_t(k);
                ++covered[slot];
                const std::int32_t id = bvh.prims[slot];
                set.push_back(id);
                if (id < 0 || std::size_t(id) >= n) continue;
                const PrimBox b = prim_box(s, std::size_t(id));
                if (!contains(node, b.lo, b.hi))
                    p.add(where + " leaf box " + show_box(node.lo, node.hi) + " does not contain primitive " +
                          std::to_string(id) + " bounds " + show_box(b.lo, b.hi));
            }
            std::sort(set.begin(), set.end());
            leaf_sets.insert(set);
        }
    }
    for (std::size_t k = 0; k < bvh.nodes.size(); ++k)
        if (visits[k] == 0) p.add("node " + std::to_string(k) + " is unreachable from the root");
    for (std::size_t i = 0; i < n; ++i)
        if (covered[i] != 1) p.add("prims slot " + std::to_string(i) + " is in " + std::to_string(covered[i]) + " leaves");

    INFO(p.first);
    CHECK(p.count == 0);
    CHECK(bvh.nodes.size() == 2 * leaves - 1);  // a full binary tree
    CHECK(bvh.stats.nodes == bvh.nodes.size());
    CHECK(bvh.stats.leaves == leaves);
    CHECK(bvh.stats.depth == depth);
    CHECK(bvh.stats.max_leaf == max_leaf);
    CHECK(bvh.stats.mean_leaf == Approx(double(n) / double(leaves)));
    CHECK(std::isfinite(bvh.stats.sah_cost));
    CHECK(bvh.stats.sah_cost > 0);
    CHECK(depth <= max_traversable_depth);
    return leaf_sets;
}

// ---- rays ---------------------------------------------------------------------------------

/// Rays in SoA, padded for the widest ISA; the count is not a multiple of 16 on purpose.
struct Rays {
    std::vector<V> org, dir;
    std::vector<float> t_min;  ///< empty: every ray starts at t_min = 0
    void add(const V& o, const V& d) {
        org.push_back(o);
        dir.push_back(d);
    }
    /// From `o` through `target`, when that gives a direction.
    void aim(const V& o, const V& target) {
        const V d = target - o;
        if (rt::dot(d, d) > 0.f) add(o, rt::normalize(d));
    }
    [[nodiscard]] int size() const { return int(org.size()); }
    [[nodiscard]] rt::Ray<float> ray(int i) const {
        rt::Ray<float> r;
        r.org = org[std::size_t(i)];
        r.dir = dir[std::size_t(i)];
        r.t_min = t_min.empty() ? 0.f : t_min[std::size_t(i)];
        return r;
    }
};

struct SoA {
    explicit SoA(const Rays& r)
        : n(r.size()), ox(std::size_t(n)), oy(std::size_t(n)), oz(std::size_t(n)), dx(std::size_t(n)),
          dy(std::size_t(n)), dz(std::size_t(n)) {
        for (std::size_t i = 0; i < std::size_t(n); ++i) {
            ox[i] = r.org[i].x;
            oy[i] = r.org[i].y;
            oz[i] = r.org[i].z;
            dx[i] = r.dir[i].x;
            dy[i] = r.dir[i].y;
            dz[i] = r.dir[i].z;
        }
    }
    [[nodiscard]] rt::ProbeRays probe() const {
        return {ox.data(), oy.data(), oz.data(), dx.data(), dy.data(), dz.data(), n};
    }
    int n;
    AlignedArray<float> ox, oy, oz, dx, dy, dz;
};

/// A point on primitive `id`: on a sphere's surface (or just off it, for grazing rays), inside a
/// triangle, on one of its edges or at a vertex.
V point_on(const TestScene& s, std::size_t id, Rng& rng, bool grazing) {
    if (id < s.spheres()) {
        const float r = s.scene.spheres.radius[id];
        const float f = grazing ? rng.uniform(0.99f, 1.01f) : rng.uniform(0.f, 1.f);
        return s.center(id) + rng.unit() * (r * f);
    }
    const std::size_t j = id - s.spheres();
    const V a = s.tri_vertex(j, 0), b = s.tri_vertex(j, 1), c = s.tri_vertex(j, 2);
    const int kind = rng.integer(0, 5);
    if (kind == 0) return rng.integer(0, 2) == 0 ? a : rng.chance(0.5) ? b : c;  // a vertex
    if (kind == 1) {                                                            // on an edge
        const float t = rng.uniform(0.f, 1.f);
        const int e = rng.integer(0, 2);
        return e == 0 ? a + (b - a) * t : e == 1 ? b + (c - b) * t : c + (a - c) * t;
    }
    float beta = rng.uniform(0.f, 1.f), gamma = rng.uniform(0.f, 1.f);
    if (kind == 5) {  // just outside, across an edge
        beta = rng.uniform(-0.05f, 1.05f);
        gamma = rng.uniform(-0.05f, 1.05f);
    } else if (beta + gamma > 1.f) {
        beta = 1.f - beta;
        gamma = 1.f - gamma;
    }
    return a + (b - a) * beta + (c - a) * gamma;
}

/// Scene bounds (exact, from the primitives), for ray origins inside and outside it.
struct Bounds {
    V lo, hi;
    [[nodiscard]] V center() const { return (lo + hi) * 0.5f; }
    [[nodiscard]] float diagonal() const { return rt::length(hi - lo); }
};

Bounds bounds_of(const TestScene& s) {
    Bounds b{V(inf, inf, inf), V(-inf, -inf, -inf)};
    for (std::size_t id = 0; id < s.size(); ++id) {
        const PrimBox p = prim_box(s, id);
        b.lo = V(std::min(b.lo.x, p.lo[0]), std::min(b.lo.y, p.lo[1]), std::min(b.lo.z, p.lo[2]));
        b.hi = V(std::max(b.hi.x, p.hi[0]), std::max(b.hi.y, p.hi[1]), std::max(b.hi.z, p.hi[2]));
    }
    if (s.size() == 0) b = Bounds{V(-1, -1, -1), V(1, 1, 1)};
    return b;
}

/// An axis-aligned unit direction with the other components +0 or -0.
V axis_dir(Rng& rng) {
    const float z0 = rng.chance(0.5) ? 0.f : -0.f, z1 = rng.chance(0.5) ? 0.f : -0.f;
    const float one = rng.chance(0.5) ? 1.f : -1.f;
    const int axis = rng.integer(0, 2);
    return axis == 0 ? V(one, z0, z1) : axis == 1 ? V(z0, one, z1) : V(z0, z1, one);
}

/// A unit direction with one zero component.
V planar_dir(Rng& rng) {
    V d = rng.unit();
    const int axis = rng.integer(0, 2);
    const float zero = rng.chance(0.5) ? 0.f : -0.f;
    if (axis == 0) d.x = zero;
    if (axis == 1) d.y = zero;
    if (axis == 2) d.z = zero;
    if (rt::dot(d, d) < 1e-6f) return axis_dir(rng);
    return rt::normalize(d);
}

Rays make_rays(const TestScene& s, Rng& rng, int count) {
    const Bounds box = bounds_of(s);
    const float diag = std::max(box.diagonal(), 1e-3f);
    const auto inside = [&] {
        const float x = rng.uniform(box.lo.x, box.hi.x), y = rng.uniform(box.lo.y, box.hi.y),
                    z = rng.uniform(box.lo.z, box.hi.z);
        return V(x, y, z);
    };
    const auto outside = [&] { return box.center() + rng.unit() * (diag * rng.uniform(0.6f, 3.f)); };
    const auto any_prim = [&] { return std::size_t(rng.integer(0, int(std::max<std::size_t>(s.size(), 1)) - 1)); };
    const bool has_prims = s.size() > 0;
    Rays rays;
    while (rays.size() < count) {
        const int kind = rng.integer(0, 11);
        const V o = rng.chance(0.5) ? inside() : outside();
        switch (kind) {
            case 0: rays.add(o, rng.unit()); break;                       // random
            case 1: rays.add(o, axis_dir(rng)); break;                    // axis-aligned
            case 2: rays.add(o, planar_dir(rng)); break;                  // one zero component
            case 3:                                                       // aimed at a primitive
            case 4:
                if (has_prims) rays.aim(o, point_on(s, any_prim(), rng, false));
                break;
            case 5:  // grazing a sphere's silhouette, or across a triangle's edge
                if (has_prims) rays.aim(o, point_on(s, any_prim(), rng, true));
                break;
            case 6:  // starting on a primitive, random direction
                if (has_prims) rays.add(point_on(s, any_prim(), rng, false), rng.unit());
                break;
            case 7:  // starting on a primitive, towards another
                if (has_prims) rays.aim(point_on(s, any_prim(), rng, false), point_on(s, any_prim(), rng, false));
                break;
            case 8: {  // axis-aligned through a point of a primitive
                if (!has_prims) break;
                const V d = axis_dir(rng);
                rays.add(point_on(s, any_prim(), rng, false) - d * (diag * rng.uniform(0.f, 1.f)), d);
                break;
            }
            case 9: {  // starting exactly on a vertex or a sphere's surface point along an axis
                if (!has_prims) break;
                rays.add(point_on(s, any_prim(), rng, true), axis_dir(rng));
                break;
            }
            default: rays.add(o, rng.unit()); break;
        }
    }
    return rays;
}

// ---- brute force in parallel --------------------------------------------------------------

struct Hits {
    std::vector<float> t;
    std::vector<std::int32_t> prim;
};

/// Runs `f(i)` for every ray index on two threads (the brute force reference is the slow part).
void parallel_for(int n, const std::function<void(int)>& f) {
    const int half = n / 2;
    std::thread worker([&] {
        for (int i = half; i < n; ++i) f(i);
    });
    for (int i = 0; i < half; ++i) f(i);
    worker.join();
}

Hits brute_force(const rt::SceneData& data, const Rays& rays) {
    Hits h;
    h.t.resize(std::size_t(rays.size()));
    h.prim.resize(std::size_t(rays.size()));
    parallel_for(rays.size(), [&](int i) {
        const rt::Hit<float> hit = rt::brute_force_closest<float>(data, rays.ray(i), true);
        h.t[std::size_t(i)] = hit.t;
        h.prim[std::size_t(i)] = hit.prim;
    });
    return h;
}

std::vector<Isa> isas_to_check() {
    std::vector<Isa> isas = {Isa::scalar};
    for (Isa isa : rt::test::runnable_simd_isas()) isas.push_back(isa);
    return isas;
}

/// Compares `got` with the brute-force `want`, bit for bit; reports the first few mismatches.
void compare_hits(const char* what, const TestScene& s, const Rays& rays, const Hits& want, const Hits& got) {
    Problems p;
    for (int i = 0; i < rays.size(); ++i) {
        const std::size_t k = std::size_t(i);
        if (want.prim[k] == got.prim[k] && rt::test::bits(want.t[k]) == rt::test::bits(got.t[k])) continue;
        std::ostringstream o;
        o << "ray " << i << ": org " << show(rays.org[k]) << " dir " << show(rays.dir[k]) << "\n    brute force prim "
          << want.prim[k] << " t " << show(want.t[k]) << "; " << what << " prim " << got.prim[k] << " t "
          << show(got.t[k]);
        p.add(o.str());
    }
    INFO(what << " vs brute force, scene " << s.name << " (seed " << s.seed << "), " << rays.size() << " rays, "
              << p.count << " differ:\n"
              << p.first);
    CHECK(p.count == 0);
}

/// Brute force costs rays x primitives: it runs on the first `brute_force_rays` rays of a
/// scene (a random sample: rays are generated in random order), capped so that one scene stays
/// near 1e8 primitive tests; every ray is still traced through the BVH at every width.
int brute_force_rays(const TestScene& s, int ray_count) {
    const double budget = 1e8;
    return int(std::min<double>(ray_count, std::max(2000.0, budget / double(std::max<std::size_t>(s.size(), 1)))));
}

/// Closest hits: width 1 through the BVH equals scalar brute force (on the sample) and every
/// ISA's closest_hits equals both. Any hit: for a t_max per ray, occluded == (the closest hit
/// is nearer than t_max), at width 1 and through every ISA's any_hits.
void check_packet_plans(const TestScene& s, const rt::SceneData& data, const Rays& rays, Rng& rng);

void check_traversal(const TestScene& s, const rt::SceneData& data, int ray_count) {
    Rng rng(s.seed * 7919u + 17u);
    const Rays rays = make_rays(s, rng, ray_count);
    const int n = rays.size();
    const std::size_t count = std::size_t(n);
    Rays sample;
    const int m = brute_force_rays(s, n);
    for (int i = 0; i < m; ++i) sample.add(rays.org[std::size_t(i)], rays.dir[std::size_t(i)]);
    const Hits brute = brute_force(data, sample);

    Hits bvh;
    bvh.t.resize(count);
    bvh.prim.resize(count);
    for (int i = 0; i < n; ++i) {
        const rt::Hit<float> h = rt::intersect_closest<float>(data, rays.ray(i), true);
        bvh.t[std::size_t(i)] = h.t;
        bvh.prim[std::size_t(i)] = h.prim;
    }
    {
        Hits head;
        head.t.assign(bvh.t.begin(), bvh.t.begin() + m);
        head.prim.assign(bvh.prim.begin(), bvh.prim.begin() + m);
        compare_hits("intersect_closest<float>", s, sample, brute, head);
    }
    // The reference: brute force where it ran, the width-1 BVH elsewhere.
    Hits want = bvh;
    std::copy(brute.t.begin(), brute.t.end(), want.t.begin());
    std::copy(brute.prim.begin(), brute.prim.end(), want.prim.begin());
    std::size_t hit_count = 0;
    for (std::int32_t p : want.prim) hit_count += p != rt::no_hit ? 1 : 0;
    if (s.size() > 0) {
        INFO("scene " << s.name << ": " << hit_count << " of " << n << " rays hit");
        CHECK(hit_count > std::size_t(n) / 10);  // the scene is actually hit, not a test of misses
    } else {
        CHECK(hit_count == 0);
    }

    // t_max: exactly the closest hit (open segment: not occluded), one ulp beyond it (occluded),
    // one ulp short of it, a random fraction or multiple of it, infinity, or a random distance.
    const float far = 3.f * bounds_of(s).diagonal() + 1.f;
    std::vector<float> t_max(count);
    for (std::size_t k = 0; k < t_max.size(); ++k) {
        const float t = want.t[k];
        const int kind = rng.integer(0, 6);
        if (want.prim[k] == rt::no_hit || kind == 6) {
            t_max[k] = kind == 5 ? inf : rng.uniform(0.f, far);
        } else if (kind == 0) {
            t_max[k] = t;
        } else if (kind == 1) {
            t_max[k] = std::nextafter(t, inf);
        } else if (kind == 2) {
            t_max[k] = std::nextafter(t, 0.f);
        } else if (kind == 5) {
            t_max[k] = inf;
        } else {
            t_max[k] = t * rng.uniform(0.f, 2.f);
        }
    }
    const auto expected = [&](std::size_t k) { return want.prim[k] != rt::no_hit && want.t[k] < t_max[k]; };
    const auto occlusion_report = [&](const std::string& what, const std::function<bool(std::size_t)>& got) {
        Problems p;
        for (std::size_t k = 0; k < std::size_t(n); ++k) {
            const bool g = got(k);
            if (g == expected(k)) continue;
            std::ostringstream o;
            o << "ray " << k << ": org " << show(rays.org[k]) << " dir " << show(rays.dir[k]) << " t_max "
              << show(t_max[k]) << ": " << what << " " << g << ", closest prim " << want.prim[k] << " t "
              << show(want.t[k]) << (int(k) < m ? " (brute force)" : " (BVH)");
            p.add(o.str());
        }
        INFO(what << " vs closest hit, scene " << s.name << " (seed " << s.seed << "), " << n << " rays, " << p.count
                  << " differ:\n"
                  << p.first);
        CHECK(p.count == 0);
    };
    occlusion_report("occluded<float>", [&](std::size_t k) {
        return rt::occluded<float>(data, rays.ray(int(k)), t_max[k], true);
    });

    // Rays that start further along (t_min > 0, as secondary rays may): at, before and after
    // the closest hit. The BVH still equals brute force at width 1.
    {
        Rays later;
        const int mt = std::max(1, m / 4);
        for (int i = 0; i < mt; ++i) {
            const std::size_t k = std::size_t(i);
            later.add(rays.org[k], rays.dir[k]);
            const int kind = rng.integer(0, 3);
            const float t = want.t[k];
            later.t_min.push_back(want.prim[k] == rt::no_hit || kind == 3 ? rng.uniform(0.f, far)
                                  : kind == 0                             ? t
                                  : kind == 1                             ? std::nextafter(t, 0.f)
                                                                          : t * rng.uniform(0.f, 1.5f));
        }
        const Hits b = brute_force(data, later);
        Hits v;
        for (int i = 0; i < later.size(); ++i) {
            const rt::Hit<float> h = rt::intersect_closest<float>(data, later.ray(i), true);
            v.t.push_back(h.t);
            v.prim.push_back(h.prim);
        }
        compare_hits("intersect_closest<float> with t_min > 0", s, later, b, v);
    }

    // Through the kernel tables: about one lane in ten inactive, holding sentinels that must
    // come back untouched.
    constexpr std::uint32_t sentinel_bits = 0x7fedbeefu;  // a quiet NaN no kernel computes
    constexpr std::int32_t sentinel_prim = 0x5eed5eed, sentinel_occluded = 7;
    const SoA soa(rays);
    AlignedArray<float> tm(count);
    for (std::size_t k = 0; k < t_max.size(); ++k) tm[k] = t_max[k];
    AlignedArray<std::int32_t> active(count);
    Hits want_masked = want;
    for (std::size_t k = 0; k < count; ++k) {
        active[k] = rng.chance(0.9) ? 1 : 0;
        if (active[k] != 0) continue;
        want_masked.t[k] = rt::test::from_bits(sentinel_bits);
        want_masked.prim[k] = sentinel_prim;
    }
    for (Isa isa : isas_to_check()) {
        const rt::ProbeKernels& k = rt::probe_kernels(isa);
        const std::string name = std::string(rt::simd::isa_name(isa)) + " closest_hits";
        AlignedArray<float> t(count);
        AlignedArray<std::int32_t> prim(count);
        for (std::size_t j = 0; j < count; ++j) {
            t[j] = active[j] != 0 ? inf : rt::test::from_bits(sentinel_bits);
            prim[j] = active[j] != 0 ? rt::no_hit : sentinel_prim;
        }
        k.closest_hits(data, soa.probe(), active.data(), rt::ProbeHits{t.data(), prim.data()});
        Hits got;
        got.t.assign(t.data(), t.data() + n);
        got.prim.assign(prim.data(), prim.data() + n);
        compare_hits((name + " (vs brute force on the first " + std::to_string(m) +
                      " rays, BVH width 1 after; inactive lanes keep their sentinel)")
                         .c_str(),
                     s, rays, want_masked, got);

        AlignedArray<std::int32_t> occ(count);
        for (std::size_t j = 0; j < count; ++j) occ[j] = sentinel_occluded;  // neither 0 nor 1
        k.any_hits(data, soa.probe(), tm.data(), active.data(), occ.data());
        occlusion_report(std::string(rt::simd::isa_name(isa)) + " any_hits", [&](std::size_t j) {
            return active[j] != 0 ? occ[j] == 1 : expected(j);  // inactive lanes: checked below
        });
        std::size_t bad_values = 0, inactive_written = 0;
        for (std::size_t j = 0; j < count; ++j) {
            if (active[j] == 0) {
                inactive_written += occ[j] != sentinel_occluded ? 1 : 0;
            } else {
                bad_values += occ[j] != 0 && occ[j] != 1 ? 1 : 0;
            }
        }
        INFO(rt::simd::isa_name(isa) << " any_hits");
        CHECK(bad_values == 0);
        CHECK(inactive_written == 0);
    }
    check_packet_plans(s, data, rays, rng);
}

bool box_contains(const float lo[3], const float hi[3], const float in_lo[3], const float in_hi[3]) {
    for (int a = 0; a < 3; ++a)
        if (!(lo[a] <= in_lo[a] && in_hi[a] <= hi[a])) return false;
    return true;
}

/// The 8-wide tree: children packed first, empty slots inverted and marked, every child box
/// contains its node's or leaf's contents, every primitive in exactly one leaf lane holding its
/// exact data, padding lanes repeating the last primitive, and a stack bound of 7 per level.
void check_wide(const rt::WideBvh& w, const TestScene& s) {
    INFO("wide tree of scene " << s.name << ": " << w.nodes.size() << " nodes");
    const std::size_t n = s.size();
    const auto& triangles = w.groups_of<rt::TriangleKind>();
    const auto& spheres = w.groups_of<rt::SphereKind>();
    REQUIRE(triangles.size() >= 1);
    REQUIRE(spheres.size() >= 1);
    CHECK(triangles[0].count == 0);
    CHECK(spheres[0].count == 0);
    if (n == 0) {
        CHECK(w.nodes.empty());
        return;
    }
    REQUIRE(!w.nodes.empty());
    std::vector<int> seen(n, 0);
    Problems p;
    std::size_t depth = 0;
    struct Item {
        std::size_t node, depth;
    };
    std::vector<Item> todo{{0, 1}};
    std::vector<int> node_visits(w.nodes.size(), 0);
    while (!todo.empty()) {
        const Item it = todo.back();
        todo.pop_back();
        depth = std::max(depth, it.depth);
        if (node_visits[it.node]++ > 0) p.add("node " + std::to_string(it.node) + " reached twice");
        const rt::WideNode& node = w.nodes[it.node];
        bool ended = false;
        for (int k = 0; k < rt::wide_arity; ++k) {
            const float lo[3] = {node.x[k], node.y[k], node.z[k]};
            const float hi[3] = {node.x[k + 8], node.y[k + 8], node.z[k + 8]};
            if (node.child[k] == rt::wide_empty) {
                ended = true;
                if (!(lo[0] > hi[0] && lo[1] > hi[1] && lo[2] > hi[2])) p.add("empty slot with a real box");
                continue;
            }
            if (ended) p.add("child after an empty slot in node " + std::to_string(it.node));
            if (node.child[k] >= 0) {
                const auto c = std::size_t(node.child[k]);
                if (c <= it.node || c >= w.nodes.size()) {
                    p.add("bad child index " + std::to_string(c));
                    continue;
                }
                const rt::WideNode& child = w.nodes[c];
                for (int j = 0; j < rt::wide_arity && child.child[j] != rt::wide_empty; ++j) {
                    const float clo[3] = {child.x[j], child.y[j], child.z[j]};
                    const float chi[3] = {child.x[j + 8], child.y[j + 8], child.z[j + 8]};
                    if (!box_contains(lo, hi, clo, chi))
                        p.add("node " + std::to_string(c) + " child " + std::to_string(j) + " box " + show_box(clo, chi) +
                              " outside its parent's slot " + show_box(lo, hi));
                }
                todo.push_back({c, it.depth + 1});
                continue;
            }
            const auto check_lanes = [&](const std::int32_t* ids, int count, const char* kind) {
                if (count < 0 || count > rt::wide_arity) p.add(std::string(kind) + " group count out of range");
                for (int l = 0; l < count; ++l) {
                    const std::int32_t id = ids[l];
                    if (id < 0 || std::size_t(id) >= n) {
                        p.add(std::string(kind) + " id out of range: " + std::to_string(id));
                        continue;
                    }
                    ++seen[std::size_t(id)];
                    const PrimBox b = prim_box(s, std::size_t(id));
                    if (!box_contains(lo, hi, b.lo, b.hi))
                        p.add("primitive " + std::to_string(id) + " box " + show_box(b.lo, b.hi) + " outside leaf box " +
                              show_box(lo, hi));
                }
                for (int l = count; count > 0 && l < rt::wide_arity; ++l)
                    if (ids[l] != ids[count - 1]) p.add(std::string(kind) + " padding lane is not the last primitive");
            };
            const auto tg = std::size_t(~node.child[k]);
            const auto sg = std::size_t(node.group[rt::kind_ordinal<rt::SphereKind>][k]);
            if (tg >= triangles.size() || sg >= spheres.size()) {
                p.add("leaf group index out of range");
                continue;
            }
            const rt::TriangleGroup& t = triangles[tg];
            const rt::SphereGroup& b = spheres[sg];
            if (t.count + b.count == 0) p.add("empty leaf");
            // The one-ray group test at AVX2 and AVX-512 reads a named group's rows, never its
            // count (bvh/leaf.h, one_ray_group): a group a leaf names holds a primitive.
            if ((tg > 0 && t.count == 0) || (sg > 0 && b.count == 0)) p.add("a leaf names an empty group");
            check_lanes(t.id, t.count, "triangle");
            check_lanes(b.id, b.count, "sphere");
            for (int l = 0; l < t.count; ++l) {
                const std::size_t j = std::size_t(t.id[l]) - s.spheres();
                if (std::size_t(t.id[l]) < s.spheres() || j >= s.triangles()) {
                    p.add("triangle group holds a non-triangle id");
                    continue;
                }
                for (int v = 0; v < 3; ++v) {
                    const V want = s.tri_vertex(j, v);
                    if (t.v[3 * v][l] != want.x || t.v[3 * v + 1][l] != want.y || t.v[3 * v + 2][l] != want.z)
                        p.add("triangle " + std::to_string(t.id[l]) + " vertex data differs");
                }
            }
            for (int l = 0; l < b.count; ++l) {
                const auto i = std::size_t(b.id[l]);
                if (i >= s.spheres()) {
                    p.add("sphere group holds a non-sphere id");
                    continue;
                }
                if (b.v[0][l] != s.scene.spheres.cx[i] || b.v[1][l] != s.scene.spheres.cy[i] ||
                    b.v[2][l] != s.scene.spheres.cz[i] || b.v[3][l] != s.scene.spheres.radius[i])
                    p.add("sphere " + std::to_string(i) + " data differs");
            }
        }
    }
    for (std::size_t id = 0; id < n; ++id)
        if (seen[id] != 1) p.add("primitive " + std::to_string(id) + " is in " + std::to_string(seen[id]) + " leaves");
    for (std::size_t k = 0; k < w.nodes.size(); ++k)
        if (node_visits[k] != 1) p.add("node " + std::to_string(k) + " is unreachable or shared");
    INFO(p.count << " problems:\n" << p.first);
    CHECK(p.count == 0);
    CHECK(w.stats.depth == depth);
    CHECK(w.stack_size >= int(7 * depth + 1));
    CHECK(w.stats.nodes == w.nodes.size());
}

/// Packets take one of three paths through the wide BVH (bvh/traverse.h: plan_packet): shared
/// slab planes when every lane's direction has the same signs, per-lane planes when signs differ
/// but the rays are close, one ray at a time when they spread over the scene. Random rays mostly
/// take the last; these sets force the other two, and every path must give the width-1 answer.
void check_packet_plans(const TestScene& s, const rt::SceneData& data, const Rays& rays, Rng& rng) {
    if (s.size() == 0) return;
    // Same octant in every packet: the rays sorted by the signs of their direction.
    Rays ordered;
    const auto octant = [&](std::size_t k) {
        const V& d = rays.dir[k];
        return (std::signbit(d.x) ? 1 : 0) | (std::signbit(d.y) ? 2 : 0) | (std::signbit(d.z) ? 4 : 0);
    };
    std::vector<std::size_t> order(rays.org.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return octant(a) < octant(b); });
    for (std::size_t k : order) ordered.add(rays.org[k], rays.dir[k]);
    // Close rays whose signs differ: 16 rays from one origin around a direction with one
    // component near zero, each nudged by up to 0.01 per component.
    Rays mixed;
    const std::size_t packets = std::min<std::size_t>(rays.org.size() / 16, 2000);
    for (std::size_t p = 0; p < packets; ++p) {
        const V o = rays.org[p];
        V d = rays.dir[p];
        const int axis = rng.integer(0, 2);
        (axis == 0 ? d.x : axis == 1 ? d.y : d.z) = 0.f;
        if (rt::dot(d, d) < 1e-6f) d = V(0.f, 0.f, 1.f);
        for (int k = 0; k < 16; ++k) {
            const V n = rt::normalize(d) + V(rng.uniform(-0.01f, 0.01f), rng.uniform(-0.01f, 0.01f), rng.uniform(-0.01f, 0.01f));
            mixed.add(o, rt::normalize(n));
        }
    }
    for (const auto& [label, set] : {std::pair<const char*, const Rays*>{"octant-sorted", &ordered},
                                     std::pair<const char*, const Rays*>{"close, mixed signs", &mixed}}) {
        const std::size_t count = std::size_t(set->size());
        Hits want;
        std::vector<std::int32_t> want_occluded(count);
        AlignedArray<float> t_max(count);
        for (int i = 0; i < set->size(); ++i) {
            const rt::Hit<float> h = rt::intersect_closest<float>(data, set->ray(i), true);
            want.t.push_back(h.t);
            want.prim.push_back(h.prim);
            // Half the shadow segments end just past the hit (occluded), half just before it.
            const float tm = h.prim == rt::no_hit ? inf : rng.chance(0.5) ? std::nextafter(h.t, inf) : h.t;
            t_max[std::size_t(i)] = tm;
            want_occluded[std::size_t(i)] = rt::occluded<float>(data, set->ray(i), tm, true) ? 1 : 0;
        }
        const SoA soa(*set);
        AlignedArray<std::int32_t> active(count);
        for (std::size_t k = 0; k < count; ++k) active[k] = 1;
        for (Isa isa : isas_to_check()) {
            const rt::ProbeKernels& k = rt::probe_kernels(isa);
            AlignedArray<float> t(count);
            AlignedArray<std::int32_t> prim(count), occ(count);
            for (std::size_t j = 0; j < count; ++j) t[j] = inf, prim[j] = rt::no_hit;
            k.closest_hits(data, soa.probe(), active.data(), rt::ProbeHits{t.data(), prim.data()});
            Hits got;
            got.t.assign(t.data(), t.data() + count);
            got.prim.assign(prim.data(), prim.data() + count);
            const std::string name = std::string(rt::simd::isa_name(isa)) + " closest_hits, " + label + " packets";
            compare_hits(name.c_str(), s, *set, want, got);
            k.any_hits(data, soa.probe(), t_max.data(), active.data(), occ.data());
            std::size_t differ = 0;
            for (std::size_t j = 0; j < count; ++j) differ += occ[j] != want_occluded[j] ? 1 : 0;
            INFO(rt::simd::isa_name(isa) << " any_hits, " << label << " packets, scene " << s.name << ": " << differ
                                         << " of " << count << " differ from width 1");
            CHECK(differ == 0);
        }
    }
}

void check_scene(const TestScene& s, int ray_count) {
    const rt::SceneData data = rt::make_scene_data(s.scene);
    (void)check_tree(data.bvh, s);
    check_wide(data.wide, s);
    check_traversal(s, data, ray_count);
}

constexpr int rays_per_scene = 100000;

}  // namespace

TEST_CASE("BVH over random spheres is valid and equals brute force", "[bvh]") {
    struct Spec {
        const char* name;
        int n;
        float half, r_lo, r_hi;
    };
    const Spec specs[] = {
        {"1 sphere", 1, 5.f, 0.5f, 2.f},
        {"7 spheres", 7, 5.f, 0.5f, 2.f},
        {"1000 separate spheres", 1000, 60.f, 0.05f, 1.f},
        {"1000 overlapping spheres", 1000, 20.f, 1.f, 8.f},
        {"20000 spheres", 20000, 100.f, 0.1f, 2.f},
    };
    std::uint32_t seed = 100;
    for (const Spec& spec : specs) {
        TestScene s(spec.name, ++seed);
        Rng rng(s.seed);
        random_spheres(s, rng, spec.n, spec.half, spec.r_lo, spec.r_hi);
        check_scene(s, rays_per_scene);
    }
}

TEST_CASE("BVH over random triangle soups is valid and equals brute force", "[bvh]") {
    std::uint32_t seed = 200;
    for (int n : {1000, 20000}) {
        TestScene s(std::to_string(n) + " triangles", ++seed);
        Rng rng(s.seed);
        random_triangles(s, rng, n, n > 1000 ? 60.f : 20.f);
        check_scene(s, rays_per_scene);
    }
}

TEST_CASE("BVH over spheres and triangles together is valid and equals brute force", "[bvh]") {
    TestScene s("mixed 5000 spheres + 5000 triangles", 301);
    Rng rng(s.seed);
    random_spheres(s, rng, 5000, 50.f, 0.1f, 3.f);
    random_triangles(s, rng, 5000, 50.f);
    // A floor under everything, and a sphere resting exactly on it.
    (void)s.triangle(V(-200, -60, -200), V(200, -60, -200), V(0, -60, 300));
    s.sphere(V(0, -59, 0), 1.f);
    check_scene(s, rays_per_scene);
}

/// Spheres at +-1.5^k and triangles at y = 1.5^k for 1e-18 <= 1.5^k < 1e18.
TestScene deep_scene() {
    TestScene s("spheres and triangles at +-1.5^k, 1e-18 .. 1e18", 701);
    for (float x = 1e-18f; x < 1e18f; x *= 1.5f) {
        s.sphere(V(x, 0, 0), 0.25f * x);
        s.sphere(V(-x, 0, 0), 0.25f * x);
        (void)s.triangle(V(0, x, 0), V(0, x, x), V(x, x, 0));
    }
    return s;
}

TEST_CASE("BVH over primitives spanning 36 orders of magnitude is valid (a deep tree)", "[bvh]") {
    // Geometric sequences make binned SAH peel a few primitives per level (depth ~60 here,
    // ~90 for 1e-36 .. 1e36); the wide tree's stack bound must cover what it collapses to.
    const TestScene s = deep_scene();
    const rt::SceneData data = rt::make_scene_data(s.scene);
    (void)check_tree(data.bvh, s);
    check_wide(data.wide, s);
    CHECK(data.bvh.stats.depth > 40);  // the scene does what it is for
}

// safe_inverse (bvh/traverse.h) turns a zero direction component into 1/d = +-1e30, so the
// slab of that axis ends at t = (distance to the box face) * 1e30 instead of never: a ray
// whose origin lies within t * 1e-30 of the face of a box it really runs through (tiny boxes
// seen from far away along an axis) is culled. Brute force hits; the BVH misses. The same
// holds for components below 1e-30 that are not zero.
TEST_CASE("BVH over primitives spanning 36 orders of magnitude traces like brute force", "[bvh]") {
    const TestScene s = deep_scene();
    const rt::SceneData data = rt::make_scene_data(s.scene);
    check_traversal(s, data, rays_per_scene);
}

TEST_CASE("BVH does not cull a tiny sphere hit along an axis from far away", "[bvh]") {
    struct Case {
        float radius, distance;
    };
    for (const Case c : {Case{1e-12f, 1e19f}, Case{1e-20f, 1e11f}}) {
        TestScene s("one tiny sphere at the origin", 702);
        s.sphere(V(0, 0, 0), c.radius);
        const rt::SceneData data = rt::make_scene_data(s.scene);
        rt::Ray<float> r;
        r.org = V(0, 0, -c.distance);
        r.dir = V(0, 0, 1);
        const rt::Hit<float> want = rt::brute_force_closest<float>(data, r, true);
        const rt::Hit<float> got = rt::intersect_closest<float>(data, r, true);
        INFO("sphere radius " << c.radius << " at the origin, ray from (0, 0, " << -c.distance
                              << ") along +z: brute force prim " << want.prim << " t " << show(want.t) << ", BVH prim "
                              << got.prim << " t " << show(got.t));
        CHECK(want.prim == 0);
        CHECK(got.prim == want.prim);
        CHECK(rt::test::bits(got.t) == rt::test::bits(want.t));
        CHECK(rt::occluded<float>(data, r, inf, true));
    }
}

TEST_CASE("BVH over 1000 coincident spheres: lowest id wins", "[bvh]") {
    TestScene s("1000 identical spheres", 401);
    for (int i = 0; i < 1000; ++i) s.sphere(V(1.f, 2.f, 3.f), 1.5f);
    const rt::SceneData data = rt::make_scene_data(s.scene);
    (void)check_tree(data.bvh, s);
    check_wide(data.wide, s);
    check_traversal(s, data, 20000);
    Rng rng(s.seed);
    std::size_t hits = 0, wrong = 0;
    for (int i = 0; i < 2000; ++i) {
        rt::Ray<float> r;
        r.org = V(1.f, 2.f, 3.f) + rng.unit() * 10.f;
        r.dir = rt::normalize(V(1.f, 2.f, 3.f) + rng.in_box(0.8f) - r.org);  // |offset| < 1.39 < r
        const rt::Hit<float> h = rt::intersect_closest<float>(data, r, true);
        hits += h.prim != rt::no_hit ? 1 : 0;
        wrong += h.prim > 0 ? 1 : 0;
    }
    CHECK(hits == 2000);
    CHECK(wrong == 0);
}

TEST_CASE("BVH over 1000 coincident triangles and mixed coincident primitives", "[bvh]") {
    TestScene s("1000 identical triangles + 100 identical spheres", 402);
    for (int i = 0; i < 100; ++i) s.sphere(V(0, 0, -2), 0.5f);
    for (int i = 0; i < 1000; ++i) (void)s.triangle(V(-3, -3, 0), V(3, -3, 0), V(0, 3, 0));
    const rt::SceneData data = rt::make_scene_data(s.scene);
    (void)check_tree(data.bvh, s);
    check_wide(data.wide, s);
    check_traversal(s, data, 20000);
    // Head-on from +z every ray through the triangle hits triangle id 100 (the lowest of them),
    // at t = 5 within rounding (the watertight test's t = T / det is not exact here).
    Rng rng(s.seed);
    std::size_t wrong = 0;
    for (int i = 0; i < 2000; ++i) {
        rt::Ray<float> r;
        r.org = V(rng.uniform(-0.5f, 0.5f), rng.uniform(-0.5f, 0.5f), 5.f);
        r.dir = V(0.f, 0.f, -1.f);
        const rt::Hit<float> h = rt::intersect_closest<float>(data, r, true);
        wrong += h.prim != 100 || rt::test::ulp_distance(h.t, 5.f) > 2 ? 1 : 0;
    }
    CHECK(wrong == 0);
}

TEST_CASE("BVH of an empty scene and of one primitive", "[bvh]") {
    {
        TestScene s("empty", 501);
        const rt::SceneData data = rt::make_scene_data(s.scene);
        (void)check_tree(data.bvh, s);
        check_wide(data.wide, s);
        CHECK(data.bvh.nodes.empty());
        check_traversal(s, data, 1000);
        rt::Ray<float> r;
        r.org = V(0, 0, 0);
        r.dir = V(0, 0, -1);
        const rt::Hit<float> h = rt::intersect_closest<float>(data, r, true);
        CHECK(h.prim == rt::no_hit);
        CHECK(h.t == inf);
        CHECK_FALSE(rt::occluded<float>(data, r, inf, true));
    }
    // One primitive (a one-leaf tree), hit head-on along -z from (0, 0, z) at distance t.
    const auto check_one = [](const TestScene& s, float z, float t) {
        const rt::SceneData data = rt::make_scene_data(s.scene);
        (void)check_tree(data.bvh, s);
        check_wide(data.wide, s);
        CHECK(data.bvh.nodes.size() == 1);
        check_traversal(s, data, 20000);
        rt::Ray<float> r;
        r.org = V(0, 0, z);
        r.dir = V(0, 0, -1);
        const rt::Hit<float> h = rt::intersect_closest<float>(data, r, true);
        CHECK(h.prim == 0);
        CHECK(h.t == t);
        CHECK_FALSE(rt::occluded<float>(data, r, t, true));  // open at t_max
        CHECK(rt::occluded<float>(data, r, std::nextafter(t, inf), true));
    };
    {
        TestScene s("one sphere at the origin", 502);
        s.sphere(V(0, 0, 0), 1.f);
        check_one(s, 5.f, 4.f);
    }
    {
        TestScene s("one triangle", 503);
        (void)s.triangle(V(-1, -1, 0), V(1, -1, 0), V(0, 1, 0));
        check_one(s, 3.f, 3.f);
    }
}

TEST_CASE("BVH built on two threads is valid and traces like the one-thread build", "[bvh]") {
    // The top split runs on two threads above 65536 primitives (bvh/build.cpp).
    TestScene s("70000 spheres + 30000 triangles", 601);
    Rng rng(s.seed);
    random_spheres(s, rng, 70000, 200.f, 0.1f, 2.f);
    random_triangles(s, rng, 30000, 200.f);
    const rt::Bvh one = rt::build_bvh(s.scene.primitives(), 1);
    const rt::Bvh two = rt::build_bvh(s.scene.primitives(), 2);
    const auto sets_one = check_tree(one, s);
    const auto sets_two = check_tree(two, s);
    // The build is deterministic per subtree, so both trees should have the same leaves (in a
    // different node order): a stronger property than traversal needs, checked for the report.
    CHECK(sets_one == sets_two);
    CHECK(one.stats.leaves == two.stats.leaves);
    CHECK(one.stats.depth == two.stats.depth);

    const rt::SceneData data = rt::make_scene_data(s.scene, 2);
    rt::SceneData data_one = rt::make_scene_data(s.scene, 1);
    (void)check_tree(data.bvh, s);
    check_wide(data.wide, s);
    Rng ray_rng(s.seed + 1);
    const Rays rays = make_rays(s, ray_rng, 50000);
    Hits h1, h2;
    for (Hits* h : {&h1, &h2}) {
        h->t.resize(std::size_t(rays.size()));
        h->prim.resize(std::size_t(rays.size()));
    }
    for (int i = 0; i < rays.size(); ++i) {
        const rt::Hit<float> a = rt::intersect_closest<float>(data_one, rays.ray(i), true);
        const rt::Hit<float> b = rt::intersect_closest<float>(data, rays.ray(i), true);
        h1.t[std::size_t(i)] = a.t;
        h1.prim[std::size_t(i)] = a.prim;
        h2.t[std::size_t(i)] = b.t;
        h2.prim[std::size_t(i)] = b.prim;
    }
    compare_hits("two-thread BVH (vs one-thread BVH)", s, rays, h1, h2);
    // And both against brute force on a sample (100k primitives: brute force is slow).
    Rays sample;
    for (int i = 0; i < rays.size(); i += 50) sample.add(rays.org[std::size_t(i)], rays.dir[std::size_t(i)]);
    const Hits want = brute_force(data, sample);
    Hits got;
    for (int i = 0; i < rays.size(); i += 50) {
        got.t.push_back(h2.t[std::size_t(i)]);
        got.prim.push_back(h2.prim[std::size_t(i)]);
    }
    compare_hits("two-thread BVH", s, sample, want, got);
}
