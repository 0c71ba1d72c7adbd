// Stream traversal: closest-hit and any-hit queries of a whole set of rays (a wavefront queue's
// chunk: hundreds to a few thousand SoA rays) through the 8-wide BVH, walking the tree once with
// a list of ray ids per node (Barringer, Akenine-Moller 2014, "Dynamic Ray Stream Traversal";
// Overbeck, Ramamoorthi, Mark 2008, "Large ray packets for real-time Whitted ray tracing").
//
// SIMD: at a node, a list of at least a packet of rays tests each child box against
// the rays W at a time (the rays gathered into lanes, per-lane planes: slab_test, bvh/node_test.h),
// and each child's hit lanes are compress-stored into its list; a shorter list tests each ray
// against the 8 child boxes at once (hit_children, the one-ray test). At a leaf, a list of at
// least half a packet of rays is gathered into packets that meet each primitive broadcast
// (packet_leaf, bvh/leaf.h); a shorter one tests each ray against the group's lanes (one_ray_leaf).
// The children's lists are pushed far to near by the entry distance of each list's first ray,
// so that closest hits found early shorten the other rays' segments.
//
// Closest hits equal the one-ray and packet queries' bit for bit: every primitive hit is reached
// (padded boxes, conservative slab tests: bvh/traverse.h) and the tie rule (core/ray.h, beats)
// makes the result independent of the order primitives are met in.
//
// Memory: a StreamWork holds the per-ray state and the lists, allocated once per thread
// (stream_work()). Lists live on one stack of ids (a child's list replaces its parent's); a
// node whose children's lists would not fit sends its rays through the one-ray walk instead, and
// a query of more rays than the work holds runs in pieces: bounded memory for any tree and any
// number of rays.
#pragma once

#include <algorithm>
#include <cstring>
#include <limits>
#include <vector>

#include "bvh/leaf.h"
#include "bvh/traverse.h"
#include "bvh/walk.h"
#include "simd/aligned.h"
#include "simd/compact.h"

namespace rt {
RT_ISA_BEGIN

/// The rays of a stream query: ray i is element i of each column (`count` rays); `t_min` per
/// ray, or nullptr for 0 (the renderer's rays). Columns need no alignment.
struct StreamRays {
    const float *ox, *oy, *oz, *dx, *dy, *dz;
    const float* t_min;
    int count;
};

/// Lists of at least a packet of rays (W) test a node child by child, W rays at a time; shorter
/// lists ray by ray, 8 children at a time. Measured at AVX-512 against 6, 8 and 32 rays and
/// against either test alone (docs/benchmarks.md, "Stream traversal, session 7").
template <class Float>
inline constexpr int stream_node_simd_min = simd::lanes<Float>;
/// Lists of at least half a packet meet a leaf's primitives as packets; shorter ones ray by ray.
template <class Float>
inline constexpr int stream_leaf_packet_min = simd::lanes<Float> / 2 > 1 ? simd::lanes<Float> / 2 : 1;

/// Sets of at least this many rays are worth a stream query; the renderer traces smaller ones
/// packet by packet (docs/benchmarks.md, "Stream traversal, session 7").
inline constexpr int stream_chunk_min = 64;
/// The far end of an unbounded segment (a closest-hit query's t on entry).
inline constexpr float stream_far = std::numeric_limits<float>::infinity();

/// A list on the stack: the subtree `child` and the ids [off, off + n) of the id stack.
struct StreamEntry {
    ChildRef child;
    std::int32_t off, n;
};

/// The per-thread memory of the stream queries: per-ray state for up to `rays` rays at once,
/// the id stack (`arena` ids) and one scratch list per child. Allocated by reserve only.
struct StreamWork {
    int rays = 0, arena = 0, stride = 0;
    simd::AlignedArray<float> ix, iy, iz, t_min, t;
    simd::AlignedArray<std::int32_t> prim, ids, scratch;
    std::vector<StreamEntry> stack;

    /// Room for `ray_count` rays per piece and `arena_ids` ids of lists (at least ray_count).
    [[gnu::cold]] void reserve(int ray_count, int arena_ids) {
        rays = std::max(ray_count, 1);
        arena = std::max(arena_ids, rays);
        stride = int(simd::padded(std::size_t(rays))) + simd::max_lanes;
        for (auto* a : {&ix, &iy, &iz, &t_min, &t}) a->reset(std::size_t(rays));
        prim.reset(std::size_t(rays));
        ids.reset(std::size_t(arena));
        scratch.reset(std::size_t(wide_arity) * std::size_t(stride));
    }
};

/// Rays per piece and list ids per ray of the per-thread StreamWork: a wavefront chunk (512
/// rays) in one piece; 16 ids per ray hold the lists of every tree measured (the one-ray
/// fallback is for hostile trees).
inline constexpr int stream_rays = 1024, stream_arena_per_ray = 16;

/// The calling thread's StreamWork (allocated on first use, then reused).
[[nodiscard]] inline StreamWork& stream_work() {
    thread_local StreamWork work;
    if (work.rays == 0) work.reserve(stream_rays, stream_rays * stream_arena_per_ray);
    return work;
}

namespace stream_detail {

using simd::gather_lanes;  // base[idx] per lane, the hardware gathers (simd/lanes.h)

/// Ids list[c .. c + W) in lanes, lanes past `n` (the list's end) set to 0 (a valid ray).
template <class Float>
[[nodiscard]] RT_INLINE simd::Int<Float> load_ids(const std::int32_t* list, int c, int n, simd::Mask<Float>& live) {
    using Int = simd::Int<Float>;
    live = simd::first_lanes<Float>(n - c);
    return simd::select(live, Int::load_unaligned(list + c), Int(0));
}

/// The query of rays [0, rays.count) (at most work.rays), one body for both kinds.
template <class Float, bool any_hit>
void stream_piece(const WideBvh& bvh, const StreamRays& in, StreamWork& work) {
    using Int = simd::Int<Float>;
    constexpr int w = simd::lanes<Float>;
    const int count = in.count;
    float* const ix = work.ix.data();
    float* const iy = work.iy.data();
    float* const iz = work.iz.data();
    float* const tmin = work.t_min.data();
    float* const t = work.t.data();
    std::int32_t* const prim = work.prim.data();  // closest: hit ids; any hit: 1 if blocked
    std::int32_t* const ids = work.ids.data();
    std::int32_t* const scratch = work.scratch.data();
    constexpr float blocked_t = -std::numeric_limits<float>::infinity();  // any hit: a blocked ray's segment end

    for (int i = 0; i < count; ++i) {
        const Vec3<float> inv = safe_inverse(Vec3<float>(in.dx[i], in.dy[i], in.dz[i]));
        ix[i] = inv.x, iy[i] = inv.y, iz[i] = inv.z;
        tmin[i] = in.t_min != nullptr ? in.t_min[i] : 0.f;
        ids[i] = i;
    }
    const auto ray_of = [&](int id) RT_INLINE_LAMBDA {
        Ray<float> r;
        r.org = {in.ox[id], in.oy[id], in.oz[id]};
        r.dir = {in.dx[id], in.dy[id], in.dz[id]};
        r.t_min = tmin[id];
        return r;
    };
    // A ray's whole query by the one-ray walk (the fallback when lists do not fit).
    const auto walk = [&](int id) {
        if (any_hit && t[id] == blocked_t) return;
        const Ray<float> r = ray_of(id);
        if (query_one<Float, any_hit>(bvh, r, t[id], prim[id])) prim[id] = 1, t[id] = blocked_t;
    };

    std::vector<StreamEntry>& stack = work.stack;
    if (stack.size() < std::size_t(bvh.stack_size) + wide_arity) stack.resize(std::size_t(bvh.stack_size) + wide_arity);
    int top = 0;
    stack[std::size_t(top++)] = {{0, {}}, 0, count};
    alignas(64) float near_row[2 * wide_arity];
    while (top > 0) {
        const StreamEntry e = stack[std::size_t(--top)];
        const std::int32_t* list = ids + e.off;
        const int n = e.n;
        if (e.child.ref < 0) {
            const LeafGroups leaf = e.child.leaf();
            if (n >= stream_leaf_packet_min<Float>) {
                // SIMD: rays gathered into lanes, each primitive broadcast (packet_leaf).
                for (int c = 0; c < n; c += w) {
                    simd::Mask<Float> live;
                    const Int id = load_ids<Float>(list, c, n, live);
                    Ray<Float> ray;
                    ray.org = {gather_lanes<Float>(in.ox, id), gather_lanes<Float>(in.oy, id),
                               gather_lanes<Float>(in.oz, id)};
                    ray.dir = {gather_lanes<Float>(in.dx, id), gather_lanes<Float>(in.dy, id),
                               gather_lanes<Float>(in.dz, id)};
                    ray.t_min = gather_lanes<Float>(tmin, id);
                    Hit<Float> hit;
                    hit.t = gather_lanes<Float>(t, id);
                    if constexpr (any_hit) live = live && hit.t > Float(blocked_t);
                    else hit.prim = gather_lanes<Float>(prim, id);
                    if (simd::none(live)) continue;
                    const auto rays = packet_rays(ray, PrimitiveKinds{});
                    simd::Mask<Float> blocked(false);
                    PacketLanes<Float> lanes(ray);  // lanes as single rays where few reach a group
                    packet_leaf<Float, any_hit>(bvh, leaf, rays, lanes, hit, blocked, live);
                    alignas(64) std::int32_t lane_id[w], lane_prim[w];
                    alignas(64) float lane_t[w];
                    id.store_aligned(lane_id);
                    if constexpr (any_hit) {
                        simd::for_each_lane(blocked, [&](int k) { prim[lane_id[k]] = 1, t[lane_id[k]] = blocked_t; });
                    } else {
                        hit.t.store_aligned(lane_t);
                        hit.prim.store_aligned(lane_prim);
                        simd::for_each_lane(live, [&](int k) { t[lane_id[k]] = lane_t[k], prim[lane_id[k]] = lane_prim[k]; });
                    }
                }
            } else {
                for (int j = 0; j < n; ++j) {
                    const int id = list[j];
                    if (any_hit && t[id] == blocked_t) continue;
                    const Ray<float> r = ray_of(id);
                    OneRays rays = one_rays(PrimitiveKinds{});
                    if (one_ray_leaf<Float, any_hit>(bvh, leaf, r, rays, t[id], prim[id]))
                        prim[id] = 1, t[id] = blocked_t;
                }
            }
            continue;
        }
        const WideNode& node = bvh.nodes[std::size_t(e.child.ref)];
        int used = 0;  // children fill the first slots
        while (used < wide_arity && node.child[used] != wide_empty) ++used;
        int found[wide_arity] = {};
        float key[wide_arity];
        const int stride = work.stride;
        if (n >= stream_node_simd_min<Float>) {
            // SIMD: each child box against W rays (gathered), per-lane planes; hit ids compacted.
            for (int c = 0; c < n; c += w) {
                simd::Mask<Float> live;
                const Int id = load_ids<Float>(list, c, n, live);
                const Vec3<Float> org{gather_lanes<Float>(in.ox, id), gather_lanes<Float>(in.oy, id),
                                      gather_lanes<Float>(in.oz, id)};
                const Vec3<Float> inv{gather_lanes<Float>(ix, id), gather_lanes<Float>(iy, id),
                                      gather_lanes<Float>(iz, id)};
                const Float lo = gather_lanes<Float>(tmin, id), far = gather_lanes<Float>(t, id);
                for (int k = 0; k < used; ++k) {
                    const Vec3<Float> p0{Float(node.x[k]), Float(node.y[k]), Float(node.z[k])};
                    const Vec3<Float> p1{Float(node.x[wide_arity + k]), Float(node.y[wide_arity + k]),
                                         Float(node.z[wide_arity + k])};
                    Float near;
                    const simd::Mask<Float> m = live && slab_test(false, p0, p1, org, inv, lo, far, near);
                    const std::uint32_t bits = simd::bitmask(m);
                    if (bits == 0) continue;
                    if (found[k] == 0) key[k] = simd::lane(near, __builtin_ctz(bits));
                    found[k] += simd::compress_store<Float>(scratch + k * stride + found[k], id, m);
                }
            }
        } else {
            // SIMD: one ray against the 8 child boxes (hit_children).
            for (int j = 0; j < n; ++j) {
                const int id = list[j];
                NodeRay r;
                r.org[0] = in.ox[id], r.org[1] = in.oy[id], r.org[2] = in.oz[id];
                r.inv[0] = ix[id], r.inv[1] = iy[id], r.inv[2] = iz[id];
                for (int a = 0; a < 3; ++a) r.near_row[a] = r.inv[a] < 0.f ? wide_arity : 0;
                r.t_min = tmin[id];
                for (std::uint32_t bits = hit_children<Float>(node, r, t[id], near_row); bits != 0; bits &= bits - 1) {
                    const int k = __builtin_ctz(bits);
                    if (found[k] == 0) key[k] = near_row[k];
                    scratch[k * stride + found[k]++] = id;
                }
            }
        }
        // The children reached, sorted far to near (the nearest list ends on top of both stacks).
        int order[wide_arity], hit = 0, total = 0;
        for (int k = 0; k < used; ++k) {
            if (found[k] == 0) continue;
            int i = hit++;
            for (; i > 0 && key[order[i - 1]] < key[k]; --i) order[i] = order[i - 1];
            order[i] = k;
            total += found[k];
        }
        if (e.off + total > work.arena) {  // the lists do not fit: these rays walk alone
            for (int j = 0; j < n; ++j) walk(list[j]);
            continue;
        }
        int off = e.off;  // the parent's list is read: its children's lists replace it
        for (int i = 0; i < hit; ++i) {
            const int k = order[i];
            std::memcpy(ids + off, scratch + k * stride, sizeof(std::int32_t) * std::size_t(found[k]));
            stack[std::size_t(top++)] = {ChildRef::of(node, k), off, found[k]};
            off += found[k];
        }
        RT_ASSERT(top <= int(stack.size()));
    }
}

}  // namespace stream_detail

/// Closest hits of `rays` through the BVH: for each ray i, (t[i], prim[i]) updated in place by
/// the tie rule, t[i] starting at the segment's far end and prim[i] at no_hit (or an earlier
/// hit): the same bits as bvh_closest gives each ray. `work`: per-thread memory (stream_work()).
template <class Float>
inline void stream_closest(const WideBvh& bvh, const StreamRays& rays, float* t, std::int32_t* prim,
                           StreamWork& work) {
    if (bvh.nodes.empty()) return;
    for (int b = 0; b < rays.count; b += work.rays) {
        const int n = std::min(work.rays, rays.count - b);
        const float* tm = rays.t_min != nullptr ? rays.t_min + b : nullptr;
        const StreamRays piece{rays.ox + b, rays.oy + b, rays.oz + b, rays.dx + b, rays.dy + b, rays.dz + b, tm, n};
        std::memcpy(work.t.data(), t + b, sizeof(float) * std::size_t(n));
        std::memcpy(work.prim.data(), prim + b, sizeof(std::int32_t) * std::size_t(n));
        stream_detail::stream_piece<Float, false>(bvh, piece, work);
        std::memcpy(t + b, work.t.data(), sizeof(float) * std::size_t(n));
        std::memcpy(prim + b, work.prim.data(), sizeof(std::int32_t) * std::size_t(n));
    }
}

/// Any hits of `rays`: blocked[i] = 1 if some primitive blocks (t_min, t_max[i]), else 0 (as
/// bvh_occluded).
template <class Float>
inline void stream_occluded(const WideBvh& bvh, const StreamRays& rays, const float* t_max, std::int32_t* blocked,
                            StreamWork& work) {
    if (bvh.nodes.empty()) {
        std::fill(blocked, blocked + rays.count, 0);
        return;
    }
    for (int b = 0; b < rays.count; b += work.rays) {
        const int n = std::min(work.rays, rays.count - b);
        const float* tm = rays.t_min != nullptr ? rays.t_min + b : nullptr;
        const StreamRays piece{rays.ox + b, rays.oy + b, rays.oz + b, rays.dx + b, rays.dy + b, rays.dz + b, tm, n};
        std::memcpy(work.t.data(), t_max + b, sizeof(float) * std::size_t(n));
        std::fill(work.prim.data(), work.prim.data() + n, 0);
        stream_detail::stream_piece<Float, true>(bvh, piece, work);
        std::memcpy(blocked + b, work.prim.data(), sizeof(std::int32_t) * std::size_t(n));
    }
}

RT_ISA_END
}  // namespace rt
