// Binned SAH build of the scene BVH (Wald 2007), top split in parallel.
#include "bvh/bvh.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <thread>

namespace rt {
namespace {

struct Box {
    float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                   std::numeric_limits<float>::infinity()};
    float hi[3] = {-std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                   -std::numeric_limits<float>::infinity()};

    void grow(const Box& b) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], b.lo[a]);
            hi[a] = std::max(hi[a], b.hi[a]);
        }
    }
    void grow(const float p[3]) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], p[a]);
            hi[a] = std::max(hi[a], p[a]);
        }
    }
    [[nodiscard]] double area() const {
        if (!(hi[0] >= lo[0])) return 0;
        const double x = double(hi[0]) - lo[0], y = double(hi[1]) - lo[1], z = double(hi[2]) - lo[2];
        return 2 * (x * y + y * z + z * x);
    }
};

/// Pads a primitive box outward: a relative margin for the rounding of the primitive tests
/// (grazing hits, points on edges) plus a few ulps of the coordinates.
Box padded(Box b) {
    float extent = 0;
    for (int a = 0; a < 3; ++a) extent = std::max(extent, b.hi[a] - b.lo[a]);
    for (int a = 0; a < 3; ++a) {
        const float m = 1e-4f * extent + 4e-7f * std::max(std::fabs(b.lo[a]), std::fabs(b.hi[a]));
        b.lo[a] = std::nextafter(b.lo[a] - m, -std::numeric_limits<float>::infinity());
        b.hi[a] = std::nextafter(b.hi[a] + m, std::numeric_limits<float>::infinity());
    }
    return b;
}

struct Builder {
    std::vector<Box> boxes;        // per primitive id
    std::vector<float> centroid;   // 3 per primitive id
    std::vector<std::int32_t>& prims;

    static constexpr int bins = 32;
    static constexpr int max_leaf = 8;

    /// Builds the subtree of prims[begin, end) into `nodes` (its root at nodes[root]).
    void build(std::vector<BvhNode>& nodes, std::size_t root, std::int32_t begin, std::int32_t end, int threads) {
        Box bounds, cbounds;
        for (std::int32_t i = begin; i < end; ++i) {
            bounds.grow(boxes[std::size_t(prims[std::size_t(i)])]);
            cbounds.grow(&centroid[3 * std::size_t(prims[std::size_t(i)])]);
        }
        BvhNode& node = nodes[root];
        for (int a = 0; a < 3; ++a) {
            node.lo[a] = bounds.lo[a];
            node.hi[a] = bounds.hi[a];
        }
        const std::int32_t count = end - begin;
        const auto make_leaf = [&] {
            nodes[root].first = begin;
            nodes[root].count = std::int16_t(count);
        };
        int axis = 0;
        for (int a = 1; a < 3; ++a)
            if (cbounds.hi[a] - cbounds.lo[a] > cbounds.hi[axis] - cbounds.lo[axis]) axis = a;
        const float c_lo = cbounds.lo[axis], c_extent = cbounds.hi[axis] - cbounds.lo[axis];
        if (count <= 2) return make_leaf();
        const auto median_split = [&] {
            const std::int32_t m = begin + count / 2;
            std::nth_element(prims.begin() + begin, prims.begin() + m, prims.begin() + end,
                             [&](std::int32_t p, std::int32_t q) {
                                 const float cp = centroid[3 * std::size_t(p) + std::size_t(axis)];
                                 const float cq = centroid[3 * std::size_t(q) + std::size_t(axis)];
                                 return cp < cq || (cp == cq && p < q);
                             });
            return m;
        };
        std::int32_t mid;
        if (!(c_extent > 0)) {
            // All centroids coincide: no plane separates them; split the id range if too many.
            if (count <= max_leaf) return make_leaf();
            mid = begin + count / 2;
        } else {
            // Binned SAH: bin centroids, sweep the bins - 1 planes for the cheapest split.
            Box bin_box[bins];
            std::int32_t bin_count[bins] = {};
            const auto bin_of = [&](std::int32_t prim) {
                const float c = centroid[3 * std::size_t(prim) + std::size_t(axis)];
                return std::clamp(int(float(bins) * ((c - c_lo) / c_extent)), 0, bins - 1);
            };
            for (std::int32_t i = begin; i < end; ++i) {
                const int k = bin_of(prims[std::size_t(i)]);
                bin_box[k].grow(boxes[std::size_t(prims[std::size_t(i)])]);
                ++bin_count[k];
            }
            double right_area[bins] = {};
            std::int32_t right_count[bins] = {};
            Box acc;
            std::int32_t n = 0;
            for (int k = bins - 1; k > 0; --k) {
                acc.grow(bin_box[k]);
                n += bin_count[k];
                right_area[k] = acc.area();
                right_count[k] = n;
            }
            Box left;
            std::int32_t nl = 0;
            double best_cost = std::numeric_limits<double>::infinity();
            int best = -1;
            for (int k = 1; k < bins; ++k) {
                left.grow(bin_box[k - 1]);
                nl += bin_count[k - 1];
                if (nl == 0 || right_count[k] == 0) continue;
                const double cost = left.area() * nl + right_area[k] * right_count[k];
                if (cost < best_cost) {
                    best_cost = cost;
                    best = k;
                }
            }
            // A leaf when splitting costs more than testing everything (one traversal step
            // costs about one primitive test).
            const double split_cost = 1.0 + best_cost / std::max(bounds.area(), 1e-30);
            if (count <= max_leaf && (best < 0 || split_cost >= double(count))) return make_leaf();
            mid = best < 0 ? begin
                           : std::int32_t(std::partition(prims.begin() + begin, prims.begin() + end,
                                                         [&](std::int32_t p) { return bin_of(p) < best; }) -
                                          prims.begin());
            if (mid == begin || mid == end) mid = median_split();
        }

        nodes[root].axis = std::int16_t(axis);
        if (threads > 1 && count > 65536) {
            // Both halves at once, each into its own array, then spliced after the root's children.
            std::vector<BvhNode> left_nodes(1), right_nodes(1);
            std::thread t([&] { build(left_nodes, 0, begin, mid, 1); });
            build(right_nodes, 0, mid, end, 1);
            t.join();
            const std::size_t first = nodes.size();
            nodes[root].first = std::int32_t(first);
            nodes.resize(first + 2);
            const auto splice = [&](std::vector<BvhNode>& sub, std::size_t slot) {
                const std::size_t base = nodes.size() - 1;  // sub[k] goes to base + k for k >= 1
                BvhNode top = sub[0];
                if (top.count == 0) top.first += std::int32_t(base);
                nodes[slot] = top;
                for (std::size_t k = 1; k < sub.size(); ++k) {
                    BvhNode n = sub[k];
                    if (n.count == 0) n.first += std::int32_t(base);
                    nodes.push_back(n);
                }
            };
            splice(left_nodes, first);
            splice(right_nodes, first + 1);
            return;
        }
        const std::size_t first = nodes.size();
        nodes[root].first = std::int32_t(first);
        nodes.resize(first + 2);
        build(nodes, first, begin, mid, 1);
        build(nodes, first + 1, mid, end, 1);
    }
};

void gather_stats(const Bvh& bvh, std::size_t node, std::size_t depth, double root_area, BvhStats& s) {
    const BvhNode& n = bvh.nodes[node];
    Box b;
    for (int a = 0; a < 3; ++a) {
        b.lo[a] = n.lo[a];
        b.hi[a] = n.hi[a];
    }
    const double rel = root_area > 0 ? b.area() / root_area : 1.0;
    s.depth = std::max(s.depth, depth);
    if (n.count > 0) {
        ++s.leaves;
        s.max_leaf = std::max<std::size_t>(s.max_leaf, std::size_t(n.count));
        s.sah_cost += rel * n.count;
        return;
    }
    s.sah_cost += rel;
    gather_stats(bvh, std::size_t(n.first), depth + 1, root_area, s);
    gather_stats(bvh, std::size_t(n.first) + 1, depth + 1, root_area, s);
}

}  // namespace

Bvh build_bvh(const Spheres& spheres, const Triangles& triangles, int threads) {
    const auto t0 = std::chrono::steady_clock::now();
    Bvh bvh;
    const std::size_t ns = spheres.size(), n = ns + triangles.size();
    bvh.prims.resize(n);
    Builder b{{}, {}, bvh.prims};
    b.boxes.resize(n);
    b.centroid.resize(3 * n);
    for (std::size_t i = 0; i < ns; ++i) {
        const float c[3] = {spheres.cx[i], spheres.cy[i], spheres.cz[i]}, r = spheres.radius[i];
        Box box;
        for (int a = 0; a < 3; ++a) {
            box.lo[a] = c[a] - r;
            box.hi[a] = c[a] + r;
        }
        b.boxes[i] = padded(box);
    }
    for (std::size_t j = 0; j < triangles.size(); ++j) {
        Box box;
        const float va[3] = {triangles.ax[j], triangles.ay[j], triangles.az[j]};
        const float vb[3] = {triangles.bx[j], triangles.by[j], triangles.bz[j]};
        const float vc[3] = {triangles.cx[j], triangles.cy[j], triangles.cz[j]};
        box.grow(va);
        box.grow(vb);
        box.grow(vc);
        b.boxes[ns + j] = padded(box);
    }
    for (std::size_t i = 0; i < n; ++i) {
        bvh.prims[i] = std::int32_t(i);
        for (int a = 0; a < 3; ++a) b.centroid[3 * i + std::size_t(a)] = 0.5f * (b.boxes[i].lo[a] + b.boxes[i].hi[a]);
    }
    if (n > 0) {
        bvh.nodes.reserve(2 * n / 2 + 1);
        bvh.nodes.resize(1);
        b.build(bvh.nodes, 0, 0, std::int32_t(n), threads);
        Box root;
        for (int a = 0; a < 3; ++a) {
            root.lo[a] = bvh.nodes[0].lo[a];
            root.hi[a] = bvh.nodes[0].hi[a];
        }
        gather_stats(bvh, 0, 1, root.area(), bvh.stats);
        bvh.stats.nodes = bvh.nodes.size();
        bvh.stats.mean_leaf = double(n) / double(bvh.stats.leaves);
    }
    bvh.stats.build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return bvh;
}

std::string describe_bvh(const BvhStats& s) {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "bvh: %zu nodes, %zu leaves, depth %zu, leaf size mean %.2f max %zu, SAH cost %.2f, built in %.3f s\n",
                  s.nodes, s.leaves, s.depth, s.mean_leaf, s.max_leaf, s.sah_cost, s.build_seconds);
    return buf;
}

}  // namespace rt
