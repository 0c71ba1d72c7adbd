// Collapsing the binary SAH tree into 8-wide SoA nodes and SoA leaf groups.
#include "bvh/wide.h"

#include "bvh/memory.h"
#include "core/parallel.h"
#include "core/text.h"
#include "geometry/prim_id.h"
#include "geometry/primitives.h"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

namespace rt {
namespace {

using KindCounts = std::array<std::int32_t, kind_count>;
constexpr int last_kind = kind_count - 1;
constexpr std::size_t parallel_nodes = 65536;  // binary nodes above which two threads collapse

struct Collapser {
    const Bvh& bvh;
    const PrimitiveSet& set;
    const PrimIds ids;
    WideBvh& out;

    KindCounts* below;       // per binary node: its primitives of each kind
    std::uint8_t* leaf_fit;  // per binary node: 1 if its subtree fits one wide leaf
    std::array<std::size_t, kind_count> lanes{};
    std::size_t children = 0;
    std::vector<std::int32_t> scratch{};  // a leaf's primitive ids

    /// How a pass of `count_range` ended.
    enum class Pass { ok, big_leaf, bad_order, outside };

    /// Counts the primitives of each kind below binary nodes [from, to), and whether each subtree
    /// fits a leaf: children follow their parent in `bvh.nodes` (build.cpp appends them), so one
    /// backward pass sees both children before their parent. `outside`: a child at or after
    /// `limit` (another pass's, maybe not counted yet).
    Pass count_range(std::size_t from, std::size_t to, std::size_t limit) {
        for (std::size_t i = to; i-- > from;) {
            const BvhNode& n = bvh.nodes[i];
            KindCounts counts{};
            if (n.count > 0) {
                for (int k = 0; k < n.count; ++k) ++counts[std::size_t(ids.decode(bvh.prims[std::size_t(n.first + k)]).kind)];
                if (!fits(counts)) return Pass::big_leaf;
            } else {
                const auto c = std::size_t(n.first);
                if (c <= i) return Pass::bad_order;
                if (c + 1 >= limit) return Pass::outside;
                for (int k = 0; k < kind_count; ++k) counts[std::size_t(k)] = below[c][std::size_t(k)] + below[c + 1][std::size_t(k)];
            }
            below[i] = counts;
            leaf_fit[i] = fits(counts) ? 1 : 0;
        }
        return Pass::ok;
    }

    /// `count_range` over every node. On two threads (large trees) the descendants of the root's
    /// two children first, a block each (both builds lay them out as two blocks, build.cpp), then
    /// the nodes above them; any child outside its block sends it all back to one pass.
    void count_below(int threads) {
        const std::size_t size = bvh.nodes.size();
        std::size_t rest = size;  // [0, rest) on this thread after the blocks
        const BvhNode& root = bvh.nodes[0];
        const auto c = std::size_t(root.first);
        if (threads > 1 && size > parallel_nodes && root.count == 0 && c > 0 && c + 1 < size &&
            bvh.nodes[c].count == 0 && bvh.nodes[c + 1].count == 0) {
            const auto p = std::size_t(bvh.nodes[c].first), q = std::size_t(bvh.nodes[c + 1].first);
            const std::size_t lo = std::min(p, q), mid = std::max(p, q);
            if (lo > c + 1 && mid < size) {
                Pass there = Pass::ok, here = Pass::ok;
                fork_join(
                    true, [&] { there = count_range(mid, size, size); }, [&] { here = count_range(lo, mid, mid); });
                if (there == Pass::ok && here == Pass::ok) rest = lo;
            }
        }
        switch (count_range(0, rest, size)) {
            case Pass::ok: return;
            case Pass::big_leaf: throw std::logic_error("collapse_bvh: a binary leaf holds more than 8 primitives of a kind");
            case Pass::bad_order: throw std::logic_error("collapse_bvh: a child precedes its parent");
            case Pass::outside: throw std::logic_error("collapse_bvh: a child lies outside the tree");
        }
    }

    [[nodiscard]] static bool fits(const KindCounts& counts) {
        return std::all_of(counts.begin(), counts.end(), [](std::int32_t c) { return c <= wide_arity; });
    }

    /// True if the whole subtree fits one leaf: testing up to 8 primitives of a kind in one
    /// SIMD group costs about what one of them does, less than any node below it.
    [[nodiscard]] bool fits_leaf(std::size_t b) const { return leaf_fit[b] != 0; }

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

    /// The children of the wide node for binary node `b`; returns how many (a leaf: itself).
    int choose_kids(std::size_t b, std::size_t (&kids)[wide_arity]) const {
        int n = 0;
        if (fits_leaf(b)) {
            kids[n++] = b;
            return n;
        }
        const BvhNode& top = bvh.nodes[b];
        // Each kid's area once (in double, as box_area gives it), negative for kids that fit a leaf.
        double kid_area[wide_arity];
        const auto add = [&](int slot, std::size_t k) {
            kids[slot] = k;
            kid_area[slot] = fits_leaf(k) ? -1.0 : box_area(bvh.nodes[k].lo, bvh.nodes[k].hi);
        };
        add(n++, std::size_t(top.first));
        add(n++, std::size_t(top.first) + 1);
        while (n < wide_arity) {
            // Open the largest child too big for a leaf. Subtrees that fit a leaf stay
            // whole: splitting them further (smaller boxes, emptier groups) measured slower.
            int best = -1;
            double best_area = -1;
            for (int k = 0; k < n; ++k) {
                if (kid_area[k] >= 0 && kid_area[k] > best_area) {
                    best_area = kid_area[k];
                    best = k;
                }
            }
            if (best < 0) break;
            const std::size_t open = kids[best];
            add(best, std::size_t(bvh.nodes[open].first));
            add(n++, std::size_t(bvh.nodes[open].first) + 1);
        }
        return n;
    }

    /// A node with every child slot unused.
    [[nodiscard]] static WideNode empty_node() {
        WideNode w;
        for (int k = 0; k < wide_arity; ++k) {
            w.x[k] = w.y[k] = w.z[k] = 1e30f;
            w.x[k + wide_arity] = w.y[k + wide_arity] = w.z[k + wide_arity] = -1e30f;
            w.child[k] = wide_empty;
            for (auto& g : w.group) g[k] = 0;
        }
        return w;
    }

    /// Child slot `k` of `w` (a node at `depth`): binary subtree `kid`'s box, and its leaf
    /// groups or its wide subtree.
    void fill_slot(WideNode& w, int k, std::size_t kid, std::size_t depth) {
        const BvhNode& c = bvh.nodes[kid];
        w.x[k] = c.lo[0], w.y[k] = c.lo[1], w.z[k] = c.lo[2];
        w.x[k + wide_arity] = c.hi[0], w.y[k + wide_arity] = c.hi[1], w.z[k + wide_arity] = c.hi[2];
        if (fits_leaf(kid)) {
            const LeafGroups made = make_leaf(kid);
            w.child[k] = ~made[last_kind];
            for (int j = 0; j < last_kind; ++j) w.group[j][k] = made[std::size_t(j)];
        } else {
            w.child[k] = node(kid, depth + 1);
        }
    }

    /// The wide node for binary node `b` (a leaf becomes a node with one leaf child).
    std::int32_t node(std::size_t b, std::size_t depth) {
        out.stats.depth = std::max(out.stats.depth, depth);
        std::size_t kids[wide_arity];
        const int n = choose_kids(b, kids);
        const auto index = std::int32_t(out.nodes.size());
        out.nodes.emplace_back();
        WideNode w = empty_node();
        for (int k = 0; k < n; ++k) fill_slot(w, k, kids[k], depth);
        children += std::size_t(n);
        out.nodes[std::size_t(index)] = w;
        return index;
    }
};

/// Moves node and group indices of a part collapsed on its own (`part`, its groups numbered from
/// 1 like every WideBvh's) to where its nodes and groups land when appended to `out`.
struct Relocation {
    std::int32_t node_base = 0;
    std::array<std::int32_t, kind_count> group_base{};  // a part's group g >= 1 becomes g + base

    void apply(WideNode& w, int k) const {
        const std::int32_t c = w.child[k];
        if (c >= 0) {
            w.child[k] = c + node_base;
        } else if (c != wide_empty && ~c > 0) {
            w.child[k] = ~(~c + group_base[last_kind]);
        }
        for (int j = 0; j < last_kind; ++j)
            if (w.group[j][k] > 0) w.group[j][k] += group_base[std::size_t(j)];
    }
};

/// Builds the root on this thread and its children's subtrees on two: the first children (about
/// half the primitives) into `out` here, the others into a part of their own on another thread,
/// appended after and renumbered, so the nodes and groups come out in the order and with the
/// indices of the one-thread collapse.
void collapse_parallel(Collapser& c, const KindCounts* below) {
    std::size_t kids[wide_arity];
    const int n = c.choose_kids(0, kids);
    if (n < 2) {
        (void)c.node(0, 1);
        return;
    }
    const auto prims = [&](std::size_t k) {
        std::int64_t s = 0;
        for (const std::int32_t v : below[k]) s += v;
        return s;
    };
    std::int64_t total = 0;
    for (int k = 0; k < n; ++k) total += prims(kids[k]);
    int m = 1;  // kids [0, m) here, [m, n) there
    for (std::int64_t here = prims(kids[0]); m + 1 < n && 2 * here < total; ++m) here += prims(kids[m]);

    WideBvh part;
    // The part's groups reserved as `out`'s (not grown by doubling: each growth was a fresh
    // array of 4 KiB pages, thousands of first-touch faults per collapse).
    for_each_kind([&](auto kind) {
        auto& groups = std::get<kind_ordinal<decltype(kind)>>(part.groups);
        groups.reserve(std::get<kind_ordinal<decltype(kind)>>(c.out.groups).capacity());
        prefer_huge_pages(groups.data(), groups.capacity() * sizeof(groups[0]));
        groups.emplace_back();
    });
    part.nodes.reserve(c.out.nodes.capacity());
    prefer_huge_pages(part.nodes.data(), part.nodes.capacity() * sizeof(WideNode));
    Collapser other{c.bvh, c.set, c.ids, part, c.below, c.leaf_fit};

    c.out.stats.depth = std::max<std::size_t>(c.out.stats.depth, 1);
    c.out.nodes.emplace_back();
    WideNode w = Collapser::empty_node(), w_other = Collapser::empty_node();
    fork_join(
        true, [&] { for (int k = m; k < n; ++k) other.fill_slot(w_other, k, kids[k], 1); },
        [&] { for (int k = 0; k < m; ++k) c.fill_slot(w, k, kids[k], 1); });

    Relocation r;
    r.node_base = std::int32_t(c.out.nodes.size());
    for_each_kind([&](auto kind) {
        constexpr int j = kind_ordinal<decltype(kind)>;
        auto& to = std::get<j>(c.out.groups);
        const auto& from = std::get<j>(part.groups);
        r.group_base[j] = std::int32_t(to.size()) - 1;
        to.insert(to.end(), from.begin() + 1, from.end());
    });
    for (int k = m; k < n; ++k) {
        for (int a = 0; a < 2; ++a) {
            w.x[k + a * wide_arity] = w_other.x[k + a * wide_arity];
            w.y[k + a * wide_arity] = w_other.y[k + a * wide_arity];
            w.z[k + a * wide_arity] = w_other.z[k + a * wide_arity];
        }
        w.child[k] = w_other.child[k];
        for (int j = 0; j < last_kind; ++j) w.group[j][k] = w_other.group[j][k];
        r.apply(w, k);
    }
    for (WideNode& node : part.nodes)
        for (int k = 0; k < wide_arity; ++k) r.apply(node, k);
    c.out.nodes.insert(c.out.nodes.end(), part.nodes.begin(), part.nodes.end());
    c.out.nodes[0] = w;
    c.out.stats.depth = std::max(c.out.stats.depth, part.stats.depth);
    c.out.stats.leaves += part.stats.leaves;
    for (int j = 0; j < kind_count; ++j) c.lanes[std::size_t(j)] += other.lanes[std::size_t(j)];
    c.children += other.children + std::size_t(n);
}

}  // namespace

Bvh build_bvh(const PrimitiveSet& set, int threads) {
    const PrimIds ids(set);
    return build_bvh(
        std::size_t(ids.count()),
        [&](std::size_t begin, std::size_t end, Box3* out) { primitive_boxes(set, ids, begin, end, out); }, threads);
}

WideBvh collapse_bvh(const Bvh& bvh, const PrimitiveSet& set, int threads) {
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
    // Not zeroed: count_below writes every entry (on two threads, each its own block's pages).
    // Frame memory, as the build's (bvh/memory.h).
    const FrameArray<KindCounts> below(bvh.nodes.size());
    const FrameArray<std::uint8_t> leaf_fit(bvh.nodes.size());
    Collapser c{bvh, set, PrimIds(set), out, below.get(), leaf_fit.get()};
    c.count_below(threads);
    if (threads > 1 && bvh.nodes.size() > parallel_nodes) collapse_parallel(c, below.get());
    else (void)c.node(0, 1);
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
