// The traversal loops of the wide BVH: one ray (children in lanes) and a packet (rays in lanes).
// They visit nodes and hand leaves to a leaf intersector; they never name a primitive kind.
#pragma once

#include <array>
#include <limits>
#include <utility>
#include <vector>

#include "bvh/node_test.h"
#include "core/assert.h"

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

/// A child reference as a stack holds it: the node's `child` entry and, for a leaf, its groups
/// of the kinds other than the last (WideNode).
struct ChildRef {
    std::int32_t ref;
    std::array<std::int32_t, kind_count - 1> group;

    [[nodiscard]] RT_INLINE static ChildRef of(const WideNode& node, int k) {
        ChildRef c;
        c.ref = node.child[k];
        for (int j = 0; j + 1 < kind_count; ++j) c.group[std::size_t(j)] = node.group[j][k];
        return c;
    }
    /// The leaf's groups, one per kind (for ref < 0).
    [[nodiscard]] RT_INLINE LeafGroups leaf() const {
        LeafGroups g;
        for (int j = 0; j + 1 < kind_count; ++j) g[std::size_t(j)] = group[std::size_t(j)];
        g[kind_count - 1] = ~ref;
        return g;
    }
};

struct StackEntry {
    ChildRef child;
    float near;
};

/// One ray (SIMD: a node's children in lanes): visits, nearest first, the leaves that `r` may
/// reach before far(); calls
/// leaf(LeafGroups), which returns true to stop (an any-hit query found one).
/// Counters::node() counts each node whose children are tested.
/// The order of Embree's one-ray traverser (Fuetterling et al. 2017, "Accelerated Single Ray
/// Tracing for Wide Vector Units"): of the children hit, the nearest is taken at once; with
/// two hit, one compare decides which is pushed; with three or more, all are pushed sorted far to
/// near and the nearest popped. A popped entry is culled against the current far(). The order
/// decides only how many nodes are visited, never the hit: a leaf's candidates go through the tie
/// rule (`beats`, core/ray.h), which does not depend on the order they are met in.
template <class Float, class Counters = NoCounters, class Far, class Leaf>
RT_INLINE void traverse_single(const WideBvh& bvh, const NodeLanes<Float>& r, Far&& far, Leaf&& leaf) {
    TraversalStack<StackEntry> storage(bvh.stack_size);
    StackEntry* stack = storage.data();
    int top = 0;
    alignas(64) float near[2 * wide_arity];
    ChildRef cur{0, {}};
    for (;;) {
        while (cur.ref >= 0) {
            const WideNode& node = bvh.nodes[std::size_t(cur.ref)];
            if constexpr (counting<Counters>) Counters::node();
            std::uint32_t hits = hit_children<Float>(node, r, far(), near);
            if (hits == 0) goto pop;
            int k = __builtin_ctz(hits);
            hits &= hits - 1;
            if (hits == 0) {  // one child: no sort, no push (the common case near the leaves)
                cur = ChildRef::of(node, k);
                continue;
            }
            int j = __builtin_ctz(hits);
            hits &= hits - 1;
            if (hits == 0) {  // two: push the farther, go on with the nearer
                if (near[j] < near[k]) std::swap(j, k);
                stack[top++] = {ChildRef::of(node, j), near[j]};
                cur = ChildRef::of(node, k);
                continue;
            }
            // Three or more: push them sorted far to near, go on with the nearest.
            const int base = top;
            const bool j_first = near[j] < near[k];  // the two found so far, far one deepest
            stack[top++] = {ChildRef::of(node, j_first ? k : j), near[j_first ? k : j]};
            stack[top++] = {ChildRef::of(node, j_first ? j : k), near[j_first ? j : k]};
            for (; hits != 0; hits &= hits - 1) {
                k = __builtin_ctz(hits);
                const StackEntry n{ChildRef::of(node, k), near[k]};
                int i = top++;
                for (; i > base && stack[i - 1].near < n.near; --i) stack[i] = stack[i - 1];
                stack[i] = n;
            }
            RT_ASSERT(top <= bvh.stack_size);
            cur = stack[--top].child;
        }
        if (leaf(cur.leaf())) return;
    pop:
        for (;;) {  // the nearest entry not culled by a hit found since its push
            if (top == 0) return;
            const StackEntry& e = stack[--top];
            if (e.near <= far() * slab_widening) {
                cur = e.child;
                break;
            }
        }
    }
}

template <class Float>
struct PacketEntry {
    Float near;  ///< per lane; +inf for lanes that do not reach the subtree
    ChildRef child;
};

/// A packet (SIMD: rays in lanes, one child box at a time against all of them): visits the
/// subtrees some lane of live() reaches before far(), calling
/// leaf(LeafGroups, bounds, far_bound, reach) for leaves, `reach` the lanes that reach it (Wald,
/// Slusallek, Benthin 2001), `bounds` the packet's bounds or nullptr, `far_bound` at least every
/// live lane's far(). If `ordered`, every lane's direction has the same sign on each axis
/// (`near_row` holds the offsets of the near plane rows), so each slab's entry and exit planes
/// are the same for all lanes (see slab_test). If `cull` (an ordered packet), `bound()` gives the
/// packet's bounds (bound_packet) or nullptr, made once at the root; each node first
/// tests its children against the bounds, and only the children some lane may reach are tested
/// lane by lane (packet_children): the same children pass, without testing all-miss children
/// against every lane.
template <class Float, bool cull, class Bound, class Live, class Far, class Leaf>
RT_INLINE void traverse_packet(const WideBvh& bvh, const Ray<Float>& ray, const Vec3<Float>& inv, bool ordered,
                               const int near_row[3], Bound&& bound, Live&& live, Far&& far, Leaf&& leaf) {
    TraversalStack<PacketEntry<Float>> storage(bvh.stack_size);
    PacketEntry<Float>* stack = storage.data();
    int top = 0;
    stack[top++] = {ray.t_min, {0, {}}};
    const Float inf(std::numeric_limits<float>::infinity());
    const int nx = ordered ? near_row[0] : 0, ny = ordered ? near_row[1] : 0, nz = ordered ? near_row[2] : 0;
    // The bounds, made at the first node and kept to the end: the caller takes this loop only
    // for trees deep enough to pay for them (packet_bounds_min_nodes, bvh/packet_plan.h).
    [[maybe_unused]] const PacketBounds* bounds = nullptr;
    [[maybe_unused]] float far_bound = 0.f;  // the bounds' far distance: the largest far() of the live lanes
    if constexpr (cull) {
        bounds = bound();
        if (bounds != nullptr) far_bound = lane_max<Float>(far(), live());
    }
    while (top > 0) {
        const PacketEntry<Float> e = stack[--top];
        const simd::Mask<Float> reach = live() && e.near <= far() * Float(slab_widening);
        if (simd::none(reach)) continue;
        if (e.child.ref < 0) {
            if constexpr (cull) leaf(e.child.leaf(), bounds, far_bound, reach);
            else leaf(e.child.leaf(), nullptr, 0.f, reach);
            if (simd::none(live())) return;  // an any-hit packet whose every lane is blocked
            if (cull && bounds != nullptr) far_bound = lane_max<Float>(far(), live());
            continue;
        }
        const WideNode& node = bvh.nodes[std::size_t(e.child.ref)];
        [[maybe_unused]] std::uint32_t todo = 0;
        if constexpr (cull) {
            if (bounds != nullptr) {
                todo = packet_children<Float>(node, *bounds, far_bound);
                if (todo == 0) continue;
            } else {
                int used = 0;  // the used slots (children fill the first slots)
                while (used < wide_arity && node.child[used] != wide_empty) ++used;
                todo = (1u << used) - 1;
            }
        }
        const Float t_far = far();
        const int lead = __builtin_ctz(simd::bitmask(reach));
        const int base = top;
        float keys[wide_arity];
        const auto visit = [&](int k) RT_INLINE_LAMBDA {
            Float near;
            const simd::Mask<Float> m = reach && child_hits(node, k, ordered, nx, ny, nz, ray, inv, t_far, near);
            if (simd::none(m)) return;
            // Sorted far to near by the lead lane's entry distance (the nearest is popped first).
            const PacketEntry<Float> n{simd::select(m, near, inf), ChildRef::of(node, k)};
            const float key = simd::lane(near, lead);
            int i = top++;
            for (; i > base && keys[i - 1 - base] < key; --i) {
                stack[i] = stack[i - 1];
                keys[i - base] = keys[i - 1 - base];
            }
            stack[i] = n;
            keys[i - base] = key;
        };
        if constexpr (cull) {
            for (; todo != 0; todo &= todo - 1) visit(__builtin_ctz(todo));
        } else {
            for (int k = 0; k < wide_arity && node.child[k] != wide_empty; ++k) visit(k);
        }
        RT_ASSERT(top <= bvh.stack_size);
    }
}

RT_ISA_END
}  // namespace rt
