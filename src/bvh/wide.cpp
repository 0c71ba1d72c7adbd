// Collapsing the binary SAH tree into 8-wide SoA nodes and SoA leaf groups.
#include "bvh/wide.h"

#include "bvh/memory.h"
#include "core/text.h"
#include "geometry/prim_id.h"
#include "geometry/primitives.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace rt {
namespace {

using KindCounts = std::array<std::int32_t, kind_count>;
constexpr int last_kind = kind_count - 1;

struct Collapser {
    const Bvh& bvh;
    const PrimitiveSet& set;
    const PrimIds ids;
    WideBvh& out;
    std::array<std::size_t, kind_count> lanes{};
    std::size_t children = 0;

    std::vector<KindCounts> below{};      // per binary node: its primitives of each kind
    std::vector<std::int32_t> scratch{};  // a leaf's primitive ids

    /// Counts the primitives of each kind in binary subtree `i`.
    void count_below(std::size_t i) {
        const BvhNode& n = bvh.nodes[i];
        if (n.count > 0) {
            for (int k = 0; k < n.count; ++k) ++below[i][std::size_t(ids.decode(bvh.prims[std::size_t(n.first + k)]).kind)];
            if (!fits(below[i]))
                throw std::logic_error("collapse_bvh: a binary leaf holds more than 8 primitives of a kind");
            return;
        }
        const auto c = std::size_t(n.first);
        count_below(c);
        count_below(c + 1);
        for (int k = 0; k < kind_count; ++k) below[i][std::size_t(k)] = below[c][std::size_t(k)] + below[c + 1][std::size_t(k)];
    }

    [[nodiscard]] static bool fits(const KindCounts& counts) {
        return std::all_of(counts.begin(), counts.end(), [](std::int32_t c) { return c <= wide_arity; });
    }

    /// True if the whole subtree fits one leaf: testing up to 8 primitives of a kind in one
    /// SIMD group costs about what one of them does, less than any node below it.
    [[nodiscard]] bool fits_leaf(std::size_t b) const { return fits(below[b]); }

    /// Appends the primitive ids of subtree `b`, in leaf order.
    void gather(std::size_t b, std::vector<std::int32_t>& out_ids) const {
        const BvhNode& n = bvh.nodes[b];
        if (n.count > 0) {
            for (int k = 0; k < n.count; ++k) out_ids.push_back(bvh.prims[std::size_t(n.first + k)]);
        } else {
            gather(std::size_t(n.first), out_ids);
            gather(std::size_t(n.first) + 1, out_ids);
        }
    }

    /// The primitives of subtree `b` as (at most) one group per kind; returns the group indices.
    LeafGroups make_leaf(std::size_t b) {
        scratch.clear();
        gather(b, scratch);
        LeafGroups made{};
        for_each_kind([&](auto kind) {
            using K = decltype(kind);
            LeafGroup<K> g;
            for (const std::int32_t id : scratch) {
                const PrimId p = ids.decode(id);
                if (p.kind != kind_ordinal<K>) continue;
                if (g.count == wide_arity) throw std::logic_error("collapse_bvh: a leaf holds more than 8 of a kind");
                add_to_group(g, arrays_of<K>(set), std::size_t(p.index), id);
            }
            if (g.count == 0) return;
            pad_group(g);
            auto& groups = std::get<kind_ordinal<K>>(out.groups);
            made[kind_ordinal<K>] = std::int32_t(groups.size());
            groups.push_back(g);
            lanes[kind_ordinal<K>] += std::size_t(g.count);
        });
        ++out.stats.leaves;
        return made;
    }

    /// The wide node for binary node `b` (a leaf becomes a node with one leaf child).
    std::int32_t node(std::size_t b, std::size_t depth) {
        out.stats.depth = std::max(out.stats.depth, depth);
        std::size_t kids[wide_arity];
        int n = 0;
        const BvhNode& top = bvh.nodes[b];
        const auto area = [&](std::size_t k) { return box_area(bvh.nodes[k].lo, bvh.nodes[k].hi); };
        if (fits_leaf(b)) {
            kids[n++] = b;
        } else {
            kids[n++] = std::size_t(top.first);
            kids[n++] = std::size_t(top.first) + 1;
            while (n < wide_arity) {
                // Open the largest child too big for a leaf. Subtrees that fit a leaf stay
                // whole: splitting them further (smaller boxes, emptier groups) measured slower.
                int best = -1;
                double best_area = -1;
                for (int k = 0; k < n; ++k) {
                    if (!fits_leaf(kids[k]) && area(kids[k]) > best_area) {
                        best_area = area(kids[k]);
                        best = k;
                    }
                }
                if (best < 0) break;
                const std::size_t open = kids[best];
                kids[best] = std::size_t(bvh.nodes[open].first);
                kids[n++] = std::size_t(bvh.nodes[open].first) + 1;
            }
        }
        const auto index = std::int32_t(out.nodes.size());
        out.nodes.emplace_back();
        WideNode w;
        for (int k = 0; k < wide_arity; ++k) {
            w.x[k] = w.y[k] = w.z[k] = 1e30f;
            w.x[k + wide_arity] = w.y[k + wide_arity] = w.z[k + wide_arity] = -1e30f;
            w.child[k] = wide_empty;
            for (auto& g : w.group) g[k] = 0;
        }
        for (int k = 0; k < n; ++k) {
            const BvhNode& c = bvh.nodes[kids[k]];
            w.x[k] = c.lo[0], w.y[k] = c.lo[1], w.z[k] = c.lo[2];
            w.x[k + wide_arity] = c.hi[0], w.y[k + wide_arity] = c.hi[1], w.z[k + wide_arity] = c.hi[2];
            if (fits_leaf(kids[k])) {
                const LeafGroups made = make_leaf(kids[k]);
                w.child[k] = ~made[last_kind];
                for (int j = 0; j < last_kind; ++j) w.group[j][k] = made[std::size_t(j)];
            } else {
                w.child[k] = node(kids[k], depth + 1);
            }
        }
        children += std::size_t(n);
        out.nodes[std::size_t(index)] = w;
        return index;
    }
};

}  // namespace

Bvh build_bvh(const PrimitiveSet& set, int threads) {
    const PrimIds ids(set);
    return build_bvh(
        std::size_t(ids.count()),
        [&](std::size_t begin, std::size_t end, Box3* out) { primitive_boxes(set, ids, begin, end, out); }, threads);
}

WideBvh collapse_bvh(const Bvh& bvh, const PrimitiveSet& set) {
    WideBvh out;
    for_each_kind([&](auto kind) { std::get<kind_ordinal<decltype(kind)>>(out.groups).emplace_back(); });  // group 0: none
    if (bvh.nodes.empty()) return out;
    // Upper bounds: every wide leaf holds at least one binary leaf, every wide node at least
    // one binary inner node (or is the root); huge pages spare the fresh memory's page faults.
    const std::size_t binary_leaves = bvh.stats.leaves > 0 ? bvh.stats.leaves : bvh.nodes.size();
    out.nodes.reserve(bvh.nodes.size() - binary_leaves + 1);
    prefer_huge_pages(out.nodes.data(), out.nodes.capacity() * sizeof(WideNode));
    for_each_kind([&](auto kind) {
        using K = decltype(kind);
        auto& groups = std::get<kind_ordinal<K>>(out.groups);
        groups.reserve(std::min(binary_leaves, K::size(arrays_of<K>(set))) + 1);
        prefer_huge_pages(groups.data(), groups.capacity() * sizeof(LeafGroup<K>));
    });
    Collapser c{bvh, set, PrimIds(set), out};
    c.below.assign(bvh.nodes.size(), KindCounts{});
    c.count_below(0);
    (void)c.node(0, 1);
    out.stack_size = int(7 * out.stats.depth + 1);
    const BvhNode& root = bvh.nodes[0];
    out.extent = (root.hi[0] - root.lo[0]) + (root.hi[1] - root.lo[1]) + (root.hi[2] - root.lo[2]);
    out.stats.nodes = out.nodes.size();
    out.stats.mean_children = double(c.children) / double(out.nodes.size());
    for_each_kind([&](auto kind) {
        constexpr int k = kind_ordinal<decltype(kind)>;
        const std::size_t groups = std::get<k>(out.groups).size();
        out.stats.lanes_used[k] = groups > 1 ? double(c.lanes[k]) / double((groups - 1) * wide_arity) : 0.0;
    });
    return out;
}

std::string describe_wide(const WideStats& s) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "wide bvh: %s, %s, depth %zu, %.2f children per node, leaf group lanes used:",
                  count_of(s.nodes, "8-wide node", "8-wide nodes").c_str(), count_of(s.leaves, "leaf", "leaves").c_str(),
                  s.depth, s.mean_children);
    std::string line = buf;
    const char* separator = " ";
    // The last kind first, as leaves test their groups (bvh/leaf.h).
    for_each_kind_reversed([&](auto kind) {
        using K = decltype(kind);
        std::snprintf(buf, sizeof buf, "%s%s %.0f%%", separator, K::plural, 100 * s.lanes_used[kind_ordinal<K>]);
        line += buf;
        separator = ", ";
    });
    return line + "\n";
}

}  // namespace rt
