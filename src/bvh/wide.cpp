// Collapsing the binary SAH tree into 8-wide SoA nodes and SoA leaf groups.
#include "bvh/wide.h"

#include "bvh/memory.h"
#include "core/text.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace rt {
namespace {

double area(const BvhNode& n) {
    const double x = double(n.hi[0]) - n.lo[0], y = double(n.hi[1]) - n.lo[1], z = double(n.hi[2]) - n.lo[2];
    return 2 * (x * y + y * z + z * x);
}

struct Collapser {
    const Bvh& bvh;
    const Spheres& spheres;
    const Triangles& triangles;
    WideBvh& out;
    std::size_t tri_lanes = 0, sphere_lanes = 0, children = 0;

    std::vector<std::int32_t> spheres_below{}, triangles_below{};  // per binary node
    std::vector<std::int32_t> scratch{};                           // a leaf's primitive ids

    /// Counts the spheres and triangles of binary subtree `i`.
    void count_below(std::size_t i) {
        const BvhNode& n = bvh.nodes[i];
        if (n.count > 0) {
            const auto n_spheres = std::int32_t(spheres.size());
            for (int k = 0; k < n.count; ++k)
                ++(bvh.prims[std::size_t(n.first + k)] < n_spheres ? spheres_below : triangles_below)[i];
            if (spheres_below[i] > wide_arity || triangles_below[i] > wide_arity)
                throw std::logic_error("collapse_bvh: a binary leaf holds more than 8 primitives of a kind");
            return;
        }
        const auto c = std::size_t(n.first);
        count_below(c);
        count_below(c + 1);
        spheres_below[i] = spheres_below[c] + spheres_below[c + 1];
        triangles_below[i] = triangles_below[c] + triangles_below[c + 1];
    }

    /// True if the whole subtree fits one leaf: testing up to 8 primitives of a kind in one
    /// SIMD group costs about what one of them does, less than any node below it.
    [[nodiscard]] bool fits_leaf(std::size_t b) const {
        return spheres_below[b] <= wide_arity && triangles_below[b] <= wide_arity;
    }

    /// Appends the primitive ids of subtree `b`, in leaf order.
    void gather(std::size_t b, std::vector<std::int32_t>& ids) const {
        const BvhNode& n = bvh.nodes[b];
        if (n.count > 0) {
            for (int k = 0; k < n.count; ++k) ids.push_back(bvh.prims[std::size_t(n.first + k)]);
        } else {
            gather(std::size_t(n.first), ids);
            gather(std::size_t(n.first) + 1, ids);
        }
    }

    /// The primitives of subtree `b` as (at most) one triangle group and one sphere group.
    void make_leaf(std::size_t b, std::int32_t& child, std::int32_t& sphere_group) {
        const auto n_spheres = std::int32_t(spheres.size());
        std::vector<std::int32_t>& ids = scratch;
        ids.clear();
        gather(b, ids);
        TriangleGroup tg;
        SphereGroup sg;
        tg.count = sg.count = 0;
        for (const std::int32_t id : ids) {
            if (id < n_spheres) {
                if (sg.count == wide_arity) throw std::logic_error("collapse_bvh: a leaf holds more than 8 spheres");
                const auto i = std::size_t(id);
                const float row[4] = {spheres.cx[i], spheres.cy[i], spheres.cz[i], spheres.radius[i]};
                for (int r = 0; r < 4; ++r) sg.v[r][sg.count] = row[r];
                sg.id[sg.count++] = id;
            } else {
                if (tg.count == wide_arity) throw std::logic_error("collapse_bvh: a leaf holds more than 8 triangles");
                const auto j = std::size_t(id - n_spheres);
                const float row[9] = {triangles.ax[j], triangles.ay[j], triangles.az[j],
                                      triangles.bx[j], triangles.by[j], triangles.bz[j],
                                      triangles.cx[j], triangles.cy[j], triangles.cz[j]};
                for (int r = 0; r < 9; ++r) tg.v[r][tg.count] = row[r];
                tg.id[tg.count++] = id;
            }
        }
        // Padding lanes repeat the last primitive: the same (t, id) twice changes no answer.
        for (int k = tg.count; k > 0 && k < wide_arity; ++k) {
            for (auto& r : tg.v) r[k] = r[tg.count - 1];
            tg.id[k] = tg.id[tg.count - 1];
        }
        for (int k = sg.count; k > 0 && k < wide_arity; ++k) {
            for (auto& r : sg.v) r[k] = r[sg.count - 1];
            sg.id[k] = sg.id[sg.count - 1];
        }
        child = ~std::int32_t(0);
        sphere_group = 0;
        if (tg.count > 0) {
            child = ~std::int32_t(out.triangles.size());
            out.triangles.push_back(tg);
            tri_lanes += std::size_t(tg.count);
        }
        if (sg.count > 0) {
            sphere_group = std::int32_t(out.spheres.size());
            out.spheres.push_back(sg);
            sphere_lanes += std::size_t(sg.count);
        }
        ++out.stats.leaves;
    }

    /// The wide node for binary node `b` (a leaf becomes a node with one leaf child).
    std::int32_t node(std::size_t b, std::size_t depth) {
        out.stats.depth = std::max(out.stats.depth, depth);
        std::size_t kids[wide_arity];
        int n = 0;
        const BvhNode& top = bvh.nodes[b];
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
                    const BvhNode& c = bvh.nodes[kids[k]];
                    if (!fits_leaf(kids[k]) && area(c) > best_area) {
                        best_area = area(c);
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
            w.spheres[k] = 0;
        }
        for (int k = 0; k < n; ++k) {
            const BvhNode& c = bvh.nodes[kids[k]];
            w.x[k] = c.lo[0], w.y[k] = c.lo[1], w.z[k] = c.lo[2];
            w.x[k + wide_arity] = c.hi[0], w.y[k + wide_arity] = c.hi[1], w.z[k + wide_arity] = c.hi[2];
            if (fits_leaf(kids[k])) {
                make_leaf(kids[k], w.child[k], w.spheres[k]);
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

WideBvh collapse_bvh(const Bvh& bvh, const Spheres& spheres, const Triangles& triangles) {
    WideBvh out;
    out.triangles.emplace_back();  // group 0: none
    out.spheres.emplace_back();
    if (bvh.nodes.empty()) return out;
    // Upper bounds: every wide leaf holds at least one binary leaf, every wide node at least
    // one binary inner node (or is the root); huge pages spare the fresh memory's page faults.
    const std::size_t binary_leaves = bvh.stats.leaves > 0 ? bvh.stats.leaves : bvh.nodes.size();
    out.nodes.reserve(bvh.nodes.size() - binary_leaves + 1);
    out.triangles.reserve(std::min(binary_leaves, triangles.size()) + 1);
    out.spheres.reserve(std::min(binary_leaves, spheres.size()) + 1);
    prefer_huge_pages(out.nodes.data(), out.nodes.capacity() * sizeof(WideNode));
    prefer_huge_pages(out.triangles.data(), out.triangles.capacity() * sizeof(TriangleGroup));
    prefer_huge_pages(out.spheres.data(), out.spheres.capacity() * sizeof(SphereGroup));
    Collapser c{bvh, spheres, triangles, out};
    c.spheres_below.assign(bvh.nodes.size(), 0);
    c.triangles_below.assign(bvh.nodes.size(), 0);
    c.count_below(0);
    (void)c.node(0, 1);
    out.stack_size = int(7 * out.stats.depth + 1);
    const BvhNode& root = bvh.nodes[0];
    out.extent = (root.hi[0] - root.lo[0]) + (root.hi[1] - root.lo[1]) + (root.hi[2] - root.lo[2]);
    out.stats.nodes = out.nodes.size();
    out.stats.mean_children = double(c.children) / double(out.nodes.size());
    const auto lanes = [](std::size_t used, std::size_t groups) {
        return groups > 1 ? double(used) / double((groups - 1) * wide_arity) : 0.0;
    };
    out.stats.triangle_lanes_used = lanes(c.tri_lanes, out.triangles.size());
    out.stats.sphere_lanes_used = lanes(c.sphere_lanes, out.spheres.size());
    return out;
}

std::string describe_wide(const WideStats& s) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "wide bvh: %s, %s, depth %zu, %.2f children per node, "
                  "leaf group lanes used: triangles %.0f%%, spheres %.0f%%\n",
                  count_of(s.nodes, "8-wide node", "8-wide nodes").c_str(), count_of(s.leaves, "leaf", "leaves").c_str(),
                  s.depth, s.mean_children, 100 * s.triangle_lanes_used, 100 * s.sphere_lanes_used);
    return buf;
}

}  // namespace rt
