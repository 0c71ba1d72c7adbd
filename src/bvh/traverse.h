// Traversal of the 8-wide BVH (bvh/wide.h), closest hit and any hit.
//
// One ray: the 8 child boxes of a node are tested together, one child per lane (one SIMD slab
// test), the children hit are visited nearest first, and a leaf's triangles or spheres are
// tested together, one primitive per lane (Wald, Benthin, Boulos 2008; Embree's BVH8).
// A packet (W rays, one per lane) whose directions share an octant: each child box is tested
// against all W rays and a subtree no live lane reaches is skipped (Wald, Slusallek, Benthin
// 2001); a packet whose directions differ in sign is traced one ray at a time, as measured
// faster than any packet/single hybrid we tried (docs/benchmarks.md).
// Slab tests are made conservative as in Ize 2013, "Robust BVH ray traversal"; with boxes padded
// by the build, any primitive hit is reached, so every traversal order finds the same hit.
#pragma once

#include <algorithm>
#include <type_traits>
#include <vector>

#include "bvh/wide.h"
#include "core/assert.h"
#include "geometry/sphere.h"
#include "geometry/triangle.h"

namespace rt {
RT_ISA_BEGIN

/// The counters of a render that asks for no AOV. Counters are a template parameter of the
/// traversal and the renderers, never a function parameter, and every count is made under
/// `if constexpr (counting<Counters>)`: with NoCounters the compiler sees the very code it would
/// without counters (docs/benchmarks.md has the instruction counts). render/aov_counters.h has
/// the counting kind; counting happens in the one-ray walk only.
struct NoCounters {
    static constexpr bool enabled = false;
};

template <class Counters>
inline constexpr bool counting = Counters::enabled;

/// Far distances are widened by 1 + 2 gamma(3) so that the slab test never rejects a ray that
/// meets the box (Ize 2013).
inline constexpr float slab_widening = 1.00000036f;

/// 1 / d per component; a (near) zero component becomes +-1e38, so that 0 * inv is 0, not NaN,
/// and any slab the origin is not inside ends beyond the float range of distances that matter
/// (|lo - o| * 1e38 overflows to inf above 3.4; below, it still exceeds 1e38 * |lo - o|).
template <class Float>
[[nodiscard]] inline Vec3<Float> safe_inverse(const Vec3<Float>& d) {
    const auto inv = [](const Float& c) {
        const Float big = simd::select(c < Float(0.f), Float(-1e38f), Float(1e38f));
        return simd::select(simd::abs(c) < Float(1e-38f), big, Float(1.f) / c);
    };
    return {inv(d.x), inv(d.y), inv(d.z)};
}

[[nodiscard]] inline SphereData sphere_at(const Spheres& s, std::size_t i) {
    return {Float3{s.cx[i], s.cy[i], s.cz[i]}, s.radius[i]};
}
[[nodiscard]] inline TriangleData triangle_at(const Triangles& t, std::size_t i) {
    return {Float3{t.ax[i], t.ay[i], t.az[i]}, Float3{t.bx[i], t.by[i], t.bz[i]}, Float3{t.cx[i], t.cy[i], t.cz[i]}};
}

// ---- one ray, children and primitives in lanes ---------------------------------------------

/// A ray prepared once for a whole traversal: reciprocal direction, the offset of each axis's
/// near plane row in a node (0: lo, 8: hi), and the watertight test's permutation and shear.
struct SingleRay {
    float org[3], dir[3], inv[3], t_min;
    int near_row[3];
    int kx, ky, kz;
    float sx, sy, sz;
};

[[nodiscard]] inline SingleRay prepare_single_ray(const Ray<float>& ray) {
    SingleRay r;
    const float o[3] = {ray.org.x, ray.org.y, ray.org.z}, d[3] = {ray.dir.x, ray.dir.y, ray.dir.z};
    const Vec3<float> inv = safe_inverse(ray.dir);
    const float iv[3] = {inv.x, inv.y, inv.z};
    for (int a = 0; a < 3; ++a) {
        r.org[a] = o[a];
        r.dir[a] = d[a];
        r.inv[a] = iv[a];
        r.near_row[a] = iv[a] < 0.f ? wide_arity : 0;
    }
    r.t_min = ray.t_min;
    // The same permutation and shear as prepare_triangle_ray at width 1, as indices.
    const TriangleRay<float> t = prepare_triangle_ray(ray);
    r.kz = t.kz_is_x ? 0 : t.kz_is_y ? 1 : 2;
    r.kx = (r.kz + 1) % 3;
    r.ky = (r.kx + 1) % 3;
    if (t.swap) std::swap(r.kx, r.ky);
    r.sx = t.sx;
    r.sy = t.sy;
    r.sz = t.sz;
    return r;
}

/// Children per SIMD chunk of a node or leaf group: 8, or 4 on SSE, or 1 at width 1.
template <class Float>
inline constexpr int row_lanes = simd::lanes<Float> < wide_arity ? simd::lanes<Float> : wide_arity;

/// Bit k set for each child k of `node` that ray `r` may reach before `t_far`; near[k] is its
/// entry distance. An AVX-512 register tests the 8 children in its low half.
template <class Float>
[[nodiscard]] inline std::uint32_t hit_children(const WideNode& node, const SingleRay& r, float t_far,
                                                float* near /* 16, aligned 64 */) {
    constexpr int step = row_lanes<Float>;
    const float* rows[3] = {node.x, node.y, node.z};
    std::uint32_t hits = 0;
    for (int c = 0; c < wide_arity; c += step) {
        Float lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            const Float o(r.org[a]), inv(r.inv[a]);
            lo[a] = (simd::load_row<Float>(rows[a] + r.near_row[a] + c) - o) * inv;
            hi[a] = (simd::load_row<Float>(rows[a] + (wide_arity - r.near_row[a]) + c) - o) * inv;
        }
        using simd::fast_max, simd::fast_min;
        const Float t_near = fast_max(fast_max(lo[0], lo[1]), fast_max(lo[2], Float(r.t_min)));
        const Float t_exit = fast_min(fast_min(hi[0], hi[1]), fast_min(hi[2], Float(t_far)));
        simd::store<Float>(near + c, t_near);
        hits |= simd::bitmask(t_near <= t_exit * Float(slab_widening)) << c;
    }
    return hits & ((1u << wide_arity) - 1);
}

struct StackEntry {
    std::int32_t ref, spheres;
    float near;
};

/// A traversal stack: on the call stack up to 256 entries, else (very deep trees) on the heap.
template <class Entry>
class TraversalStack {
public:
    explicit TraversalStack(int size) {
        if (size > local_size) {
            heap_.resize(std::size_t(size));
            data_ = heap_.data();
        }
    }
    Entry* data() { return data_; }

private:
    static constexpr int local_size = 256;
    Entry local_[local_size];
    std::vector<Entry> heap_;
    Entry* data_ = local_;
};

/// Visits, nearest first, the leaves below `start` that `r` may reach before far(); calls
/// leaf(triangle group, sphere group), which returns true to stop (any hit found).
/// Counters::node() counts each node whose children are tested.
template <class Float, class Counters = NoCounters, class Far, class Leaf>
RT_INLINE void traverse_single(const WideBvh& bvh, const SingleRay& r, StackEntry start, Far&& far, Leaf&& leaf) {
    TraversalStack<StackEntry> storage(bvh.stack_size);
    StackEntry* stack = storage.data();
    int top = 0;
    stack[top++] = start;
    alignas(64) float near[2 * wide_arity];
    while (top > 0) {
        StackEntry e = stack[--top];
        if (!(e.near <= far() * slab_widening)) continue;  // a nearer hit was found since the push
        while (e.ref >= 0) {
            const WideNode& node = bvh.nodes[std::size_t(e.ref)];
            if constexpr (counting<Counters>) Counters::node();
            std::uint32_t hits = hit_children<Float>(node, r, far(), near);
            if (hits == 0) goto next;
            int k = __builtin_ctz(hits);
            hits &= hits - 1;
            if (hits == 0) {  // one child: no sort, no push (the common case near the leaves)
                e = {node.child[k], node.spheres[k], near[k]};
                continue;
            }
            // Two or more: push them sorted far to near, continue with the nearest.
            const int base = top;
            stack[top++] = {node.child[k], node.spheres[k], near[k]};
            for (; hits != 0; hits &= hits - 1) {
                k = __builtin_ctz(hits);
                const StackEntry n{node.child[k], node.spheres[k], near[k]};
                int i = top++;
                for (; i > base && stack[i - 1].near < n.near; --i) stack[i] = stack[i - 1];
                stack[i] = n;
            }
            RT_ASSERT(top <= bvh.stack_size);
            e = stack[--top];
        }
        if (leaf(~e.ref, e.spheres)) return;
    next:;
    }
}

/// Per-lane (t, id) of a leaf group's candidates merged into (best_t, best_id) by the rule
/// of `closer`: nearer, or as near with a lower id.
template <class Float>
inline void merge_closest(const simd::Mask<Float>& candidates, const Float& t, const std::int32_t* ids,
                          float& best_t, std::int32_t& best_id) {
    if (simd::none(candidates)) return;
    alignas(64) float ts[simd::lanes<Float>];
    simd::store<Float>(ts, t);
    simd::for_each_lane(candidates, [&](int k) {
        if (ts[k] < best_t || (ts[k] == best_t && ids[k] < best_id)) {
            best_t = ts[k];
            best_id = ids[k];
        }
    });
}

/// The watertight test of one ray against a chunk of a triangle group (triangles in lanes).
template <class Float>
[[nodiscard]] inline Watertight<Float> group_watertight(const TriangleGroup& g, int c, const SingleRay& r,
                                                        const simd::Mask<Float>& live) {
    const auto vertex = [&](int v) {
        return Vec3<Float>{simd::load_row<Float>(g.v[3 * v + r.kx] + c) - Float(r.org[r.kx]),
                           simd::load_row<Float>(g.v[3 * v + r.ky] + c) - Float(r.org[r.ky]),
                           simd::load_row<Float>(g.v[3 * v + r.kz] + c) - Float(r.org[r.kz])};
    };
    return watertight_sheared(vertex(0), vertex(1), vertex(2), Float(r.sx), Float(r.sy), Float(r.sz), live);
}

/// Hit distance of one ray against a chunk of a sphere group (spheres in lanes).
template <class Float>
[[nodiscard]] inline simd::Mask<Float> group_sphere_t(const SphereGroup& g, int c, const SingleRay& r, Float& t) {
    const Vec3<Float> center{simd::load_row<Float>(g.v[0] + c), simd::load_row<Float>(g.v[1] + c),
                             simd::load_row<Float>(g.v[2] + c)};
    const Float radius = simd::load_row<Float>(g.v[3] + c);
    const Vec3<Float> org{Float(r.org[0]), Float(r.org[1]), Float(r.org[2])};
    const Vec3<Float> dir{Float(r.dir[0]), Float(r.dir[1]), Float(r.dir[2])};
    return sphere_t(center, radius * radius, org, dir, Float(r.t_min), t);
}

/// Lanes of a chunk that hold a primitive (an AVX-512 register holds 8 in 16 lanes).
template <class Float>
[[nodiscard]] inline simd::Mask<Float> row_mask() {
    if constexpr (simd::lanes<Float> > wide_arity) return simd::first_lanes<Float>(wide_arity);
    else return simd::Mask<Float>(true);
}

/// Closest hit of one ray: (t, id) updated in place; `t` starts at the segment's far end.
/// Counters::tests(n) counts the primitives tested (n per chunk of a leaf group).
template <class Float, class Counters = NoCounters>
inline void closest_single(const WideBvh& bvh, const SingleRay& r, StackEntry start, float& t, std::int32_t& id) {
    constexpr int step = row_lanes<Float>;
    const simd::Mask<Float> live = row_mask<Float>();
    const auto far = [&]() RT_INLINE_LAMBDA { return t; };
    traverse_single<Float, Counters>(bvh, r, start, far, [&](std::int32_t tg, std::int32_t sg) RT_INLINE_LAMBDA {
        if (tg != 0) {
            const TriangleGroup& g = bvh.triangles[std::size_t(tg)];
            for (int c = 0; c < g.count; c += step) {
                if constexpr (counting<Counters>) Counters::tests(std::min(step, g.count - c));
                const Watertight<Float> w = group_watertight<Float>(g, c, r, live);
                merge_closest<Float>(live && w.valid && w.t > Float(r.t_min) && w.t <= Float(t), w.t, g.id + c, t, id);
            }
        }
        if (sg != 0) {
            const SphereGroup& g = bvh.spheres[std::size_t(sg)];
            for (int c = 0; c < g.count; c += step) {
                if constexpr (counting<Counters>) Counters::tests(std::min(step, g.count - c));
                Float ts(0.f);
                const simd::Mask<Float> meets = live && group_sphere_t<Float>(g, c, r, ts);
                merge_closest<Float>(meets && ts > Float(r.t_min) && ts <= Float(t), ts, g.id + c, t, id);
            }
        }
        return false;
    });
}

/// True if something blocks (t_min, t_max) of one ray; counters as for closest_single.
template <class Float, class Counters = NoCounters>
[[nodiscard]] inline bool occluded_single(const WideBvh& bvh, const SingleRay& r, StackEntry start, float t_max) {
    constexpr int step = row_lanes<Float>;
    const simd::Mask<Float> live = row_mask<Float>();
    bool blocked = false;
    const auto far = [&]() RT_INLINE_LAMBDA { return t_max; };
    traverse_single<Float, Counters>(bvh, r, start, far, [&](std::int32_t tg, std::int32_t sg) RT_INLINE_LAMBDA {
        if (tg != 0) {
            const TriangleGroup& g = bvh.triangles[std::size_t(tg)];
            for (int c = 0; c < g.count && !blocked; c += step) {
                if constexpr (counting<Counters>) Counters::tests(std::min(step, g.count - c));
                const Watertight<Float> w = group_watertight<Float>(g, c, r, live);
                blocked = simd::any(live && w.valid && w.t > Float(r.t_min) && w.t < Float(t_max));
            }
        }
        if (sg != 0 && !blocked) {
            const SphereGroup& g = bvh.spheres[std::size_t(sg)];
            for (int c = 0; c < g.count && !blocked; c += step) {
                if constexpr (counting<Counters>) Counters::tests(std::min(step, g.count - c));
                Float ts(0.f);
                const simd::Mask<Float> meets = live && group_sphere_t<Float>(g, c, r, ts);
                blocked = simd::any(meets && ts > Float(r.t_min) && ts < Float(t_max));
            }
        }
        return blocked;
    });
    return blocked;
}

// ---- packets: one ray per lane ---------------------------------------------------------------

template <class Float>
struct PacketEntry {
    Float near;  ///< per lane; +inf for lanes that do not reach the subtree
    std::int32_t ref, spheres;
};

/// Calls f(k, lane k of `ray` prepared as a single ray) for each lane k of `active`.
template <class Float, class F>
inline void for_each_single_ray(const Ray<Float>& ray, const simd::Mask<Float>& active, F&& f) {
    constexpr int w = simd::lanes<Float>;
    alignas(64) float ox[w], oy[w], oz[w], dx[w], dy[w], dz[w], t_min[w];
    simd::store<Float>(ox, ray.org.x), simd::store<Float>(oy, ray.org.y), simd::store<Float>(oz, ray.org.z);
    simd::store<Float>(dx, ray.dir.x), simd::store<Float>(dy, ray.dir.y), simd::store<Float>(dz, ray.dir.z);
    simd::store<Float>(t_min, ray.t_min);
    simd::for_each_lane(active, [&](int k) {
        Ray<float> r;
        r.org = {ox[k], oy[k], oz[k]};
        r.dir = {dx[k], dy[k], dz[k]};
        r.t_min = t_min[k];
        f(k, prepare_single_ray(r));
    });
}

/// Visits the subtrees some lane of live() reaches before far(), calling leaf(tg, sg, reach) for
/// leaves. If `ordered`, every lane's direction has the same sign on each axis (`near_row` holds
/// the offsets of the near plane rows), so each slab's entry and exit planes are the same for
/// all lanes and the test needs no min/max per axis.
template <class Float, class Live, class Far, class Leaf>
RT_INLINE void traverse_packet(const WideBvh& bvh, const Ray<Float>& ray, const Vec3<Float>& inv, bool ordered,
                            const int near_row[3], Live&& live, Far&& far, Leaf&& leaf) {
    TraversalStack<PacketEntry<Float>> storage(bvh.stack_size);
    PacketEntry<Float>* stack = storage.data();
    int top = 0;
    stack[top++] = {ray.t_min, 0, 0};
    const Float inf(std::numeric_limits<float>::infinity());
    const int nx = near_row[0], ny = near_row[1], nz = near_row[2];
    const int fx = wide_arity - nx, fy = wide_arity - ny, fz = wide_arity - nz;
    while (top > 0) {
        const PacketEntry<Float> e = stack[--top];
        const simd::Mask<Float> reach = live() && e.near <= far() * Float(slab_widening);
        if (simd::none(reach)) continue;
        if (e.ref < 0) {
            leaf(~e.ref, e.spheres, reach);
            continue;
        }
        const WideNode& node = bvh.nodes[std::size_t(e.ref)];
        const Float t_far = far() * Float(slab_widening);
        const int lead = __builtin_ctz(simd::bitmask(reach));
        const int base = top;
        float keys[wide_arity];
        for (int k = 0; k < wide_arity && node.child[k] != wide_empty; ++k) {
            using simd::fast_max, simd::fast_min;
            Float near, exit;
            if (ordered) {
                near = fast_max(fast_max((Float(node.x[nx + k]) - ray.org.x) * inv.x,
                                         (Float(node.y[ny + k]) - ray.org.y) * inv.y),
                                fast_max((Float(node.z[nz + k]) - ray.org.z) * inv.z, ray.t_min));
                exit = fast_min(fast_min((Float(node.x[fx + k]) - ray.org.x) * inv.x,
                                         (Float(node.y[fy + k]) - ray.org.y) * inv.y),
                                (Float(node.z[fz + k]) - ray.org.z) * inv.z);
            } else {  // lanes differ in sign: each lane's near plane is the nearer of the two
                const Float x0 = (Float(node.x[k]) - ray.org.x) * inv.x, x1 = (Float(node.x[k + 8]) - ray.org.x) * inv.x;
                const Float y0 = (Float(node.y[k]) - ray.org.y) * inv.y, y1 = (Float(node.y[k + 8]) - ray.org.y) * inv.y;
                const Float z0 = (Float(node.z[k]) - ray.org.z) * inv.z, z1 = (Float(node.z[k + 8]) - ray.org.z) * inv.z;
                near = fast_max(fast_max(fast_min(x0, x1), fast_min(y0, y1)), fast_max(fast_min(z0, z1), ray.t_min));
                exit = fast_min(fast_min(fast_max(x0, x1), fast_max(y0, y1)), fast_max(z0, z1));
            }
            const simd::Mask<Float> m = reach && near <= fast_min(exit * Float(slab_widening), t_far);
            if (simd::none(m)) continue;
            // Sorted far to near by the lead lane's entry distance (the nearest is popped first).
            const PacketEntry<Float> n{simd::select(m, near, inf), node.child[k], node.spheres[k]};
            const float key = simd::lane(near, lead);
            int i = top++;
            for (; i > base && keys[i - 1 - base] < key; --i) {
                stack[i] = stack[i - 1];
                keys[i - base] = keys[i - 1 - base];
            }
            stack[i] = n;
            keys[i - base] = key;
        }
        RT_ASSERT(top <= bvh.stack_size);
    }
}

/// How a packet is traversed: together with each slab's planes shared by all lanes (every lane's
/// direction has the same signs), together with per-lane planes (signs differ, but the rays are
/// near each other: reflections of neighbouring pixels), or one ray at a time (incoherent: both
/// directions and origins spread across the scene, where packet traversal measured 2.3x slower
/// than single rays, while for the renderer's divergent packets it is faster).
enum class PacketPlan { ordered, mixed, single };

/// Incoherent: direction components spanning more than this (summed over the axes), and
/// origins spanning more than this fraction of the scene box (summed over the axes).
inline constexpr float incoherent_direction_spread = 1.0f;
inline constexpr float incoherent_origin_spread = 0.25f;

/// max - min of `x` over the lanes of `active`.
template <class Float>
[[nodiscard]] inline float lane_spread(const Float& x, const simd::Mask<Float>& active) {
    constexpr float inf = std::numeric_limits<float>::infinity();
    alignas(64) float lo[simd::lanes<Float>], hi[simd::lanes<Float>];
    simd::store<Float>(lo, simd::select(active, x, Float(inf)));
    simd::store<Float>(hi, simd::select(active, x, Float(-inf)));
    float min = inf, max = -inf;
    for (int k = 0; k < simd::lanes<Float>; ++k) min = std::min(min, lo[k]), max = std::max(max, hi[k]);
    return max - min;
}

template <class Float>
[[nodiscard]] inline PacketPlan plan_packet(const WideBvh& bvh, const Ray<Float>& ray, const Vec3<Float>& inv,
                                            const simd::Mask<Float>& active, int near_row[3]) {
    const std::uint32_t live = simd::bitmask(active);
    const std::uint32_t neg[3] = {simd::bitmask(inv.x < Float(0.f)) & live, simd::bitmask(inv.y < Float(0.f)) & live,
                                  simd::bitmask(inv.z < Float(0.f)) & live};
    bool common = true;
    for (int a = 0; a < 3; ++a) {
        common = common && (neg[a] == 0 || neg[a] == live);
        near_row[a] = neg[a] != 0 ? wide_arity : 0;
    }
    if (common) return PacketPlan::ordered;
    const float dirs = lane_spread(ray.dir.x, active) + lane_spread(ray.dir.y, active) + lane_spread(ray.dir.z, active);
    if (!(dirs > incoherent_direction_spread)) return PacketPlan::mixed;
    const float orgs = lane_spread(ray.org.x, active) + lane_spread(ray.org.y, active) + lane_spread(ray.org.z, active);
    return orgs > incoherent_origin_spread * bvh.extent ? PacketPlan::single : PacketPlan::mixed;
}

/// Primitive k of a leaf group, broadcast to every lane of a packet.
[[nodiscard]] inline TriangleData group_triangle(const TriangleGroup& g, int k) {
    return {{g.v[0][k], g.v[1][k], g.v[2][k]}, {g.v[3][k], g.v[4][k], g.v[5][k]}, {g.v[6][k], g.v[7][k], g.v[8][k]}};
}
[[nodiscard]] inline SphereData group_sphere(const SphereGroup& g, int k) {
    return {{g.v[0][k], g.v[1][k], g.v[2][k]}, g.v[3][k]};
}

// ---- the queries -----------------------------------------------------------------------------

/// Closest hit through the BVH; the same hit (primitive and t bits) as testing every primitive.
/// At width 1, `Counters` count the nodes and primitive tests of the one-ray walk; wider
/// traversal counts nothing (its work per ray depends on the packet: see render/aov.h).
template <class Float, class Counters = NoCounters>
[[nodiscard]] inline Hit<Float> bvh_closest(const WideBvh& bvh, const Ray<Float>& ray, simd::Mask<Float> active) {
    Hit<Float> hit;
    if (bvh.nodes.empty() || simd::none(active)) return hit;
    if constexpr (simd::is_scalar<Float>) {
        closest_single<float, Counters>(bvh, prepare_single_ray(ray), {0, 0, ray.t_min}, hit.t, hit.prim);
        return hit;
    } else {
        constexpr int w = simd::lanes<Float>;
        const Vec3<Float> inv = safe_inverse(ray.dir);
        int near_row[3] = {0, 0, 0};
        const PacketPlan plan = plan_packet(bvh, ray, inv, active, near_row);
        const bool ordered = plan == PacketPlan::ordered;
        if (plan == PacketPlan::single) {
            // Incoherent: one ray at a time, each testing 8 children or primitives per step.
            alignas(64) float t[w];
            alignas(64) std::int32_t id[w];
            simd::store<Float>(t, hit.t);
            simd::store<Float>(id, hit.prim);
            for_each_single_ray(ray, active, [&](int k, const SingleRay& r) {
                closest_single<Float>(bvh, r, {0, 0, r.t_min}, t[k], id[k]);
            });
            hit.t = simd::load<Float>(t);
            hit.prim = simd::load<Float>(id);
            return hit;
        }
        const TriangleRay<Float> tri_ray = prepare_triangle_ray(ray);  // once per packet, not per triangle
        traverse_packet<Float>(
            bvh, ray, inv, ordered, near_row,  //
            [&]() RT_INLINE_LAMBDA { return active; },  //
            [&]() RT_INLINE_LAMBDA { return hit.t; },
            [&](std::int32_t tg, std::int32_t sg, const simd::Mask<Float>& reach) RT_INLINE_LAMBDA {
                const TriangleGroup& g = bvh.triangles[std::size_t(tg)];
                for (int k = 0; k < g.count; ++k) {
                    (void)intersect(group_triangle(g, k), g.id[k], tri_ray, hit, reach);
                }
                const SphereGroup& b = bvh.spheres[std::size_t(sg)];
                for (int k = 0; k < b.count; ++k)
                    (void)intersect(group_sphere(b, k), b.id[k], ray, hit, reach);
            });
        return hit;
    }
}

/// Lanes of `active` whose segment (t_min, t_max) is blocked by some primitive; counters as
/// for bvh_closest.
template <class Float, class Counters = NoCounters>
[[nodiscard]] inline simd::Mask<Float> bvh_occluded(const WideBvh& bvh, const Ray<Float>& ray, const Float& t_max,
                                                    simd::Mask<Float> active) {
    if (bvh.nodes.empty() || simd::none(active)) return simd::Mask<Float>(false);
    if constexpr (simd::is_scalar<Float>) {
        return occluded_single<float, Counters>(bvh, prepare_single_ray(ray), {0, 0, ray.t_min}, t_max);
    } else {
        constexpr int w = simd::lanes<Float>;
        const Vec3<Float> inv = safe_inverse(ray.dir);
        int near_row[3] = {0, 0, 0};
        const PacketPlan plan = plan_packet(bvh, ray, inv, active, near_row);
        const bool ordered = plan == PacketPlan::ordered;
        if (plan == PacketPlan::single) {
            alignas(64) float t_max_lane[w];
            simd::store<Float>(t_max_lane, t_max);
            std::uint32_t found = 0;
            for_each_single_ray(ray, active, [&](int k, const SingleRay& r) {
                if (occluded_single<Float>(bvh, r, {0, 0, r.t_min}, t_max_lane[k])) found |= 1u << k;
            });
            return simd::from_bitmask<Float>(found);
        }
        simd::Mask<Float> blocked(false);
        const TriangleRay<Float> tri_ray = prepare_triangle_ray(ray);
        traverse_packet<Float>(
            bvh, ray, inv, ordered, near_row,  //
            [&]() RT_INLINE_LAMBDA { return active && !blocked; },  //
            [&]() RT_INLINE_LAMBDA { return t_max; },
            [&](std::int32_t tg, std::int32_t sg, const simd::Mask<Float>& reach) RT_INLINE_LAMBDA {
                const TriangleGroup& g = bvh.triangles[std::size_t(tg)];
                for (int k = 0; k < g.count; ++k) {
                    blocked = blocked || occludes(group_triangle(g, k), tri_ray, t_max, reach && !blocked);
                }
                const SphereGroup& b = bvh.spheres[std::size_t(sg)];
                for (int k = 0; k < b.count; ++k)
                    blocked = blocked || occludes(group_sphere(b, k), ray, t_max, reach && !blocked);
            });
        return blocked;
    }
}

RT_ISA_END
}  // namespace rt
