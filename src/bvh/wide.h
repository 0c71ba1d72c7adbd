// The wide BVH the renderer traverses: the binary SAH tree collapsed into 8-child nodes whose
// child boxes are stored as SoA rows, so one SIMD slab test answers "which children does this
// ray reach" (Wald, Benthin, Boulos 2008, "Getting rid of packets"; Embree's BVH8), and leaves
// whose primitives are SoA groups tested one ray against a group of lanes.
#pragma once

#include <cstdint>
#include <vector>

#include "bvh/bvh.h"
#include "scene/scene.h"

namespace rt {

/// Children per node and primitives per leaf group (8: one AVX2 register, half an AVX-512
/// one, two SSE ones).
inline constexpr int wide_arity = 8;

/// An 8-child node. Per axis, the 8 children's low planes then their high planes, so a ray
/// picks its near plane row with one offset (lo + 8 if the direction is negative). Unused
/// child slots hold an inverted box (lo = +1e30, hi = -1e30) that no slab test accepts, and
/// child == `wide_empty`. A child >= 0 is a node index; a child < 0 is a leaf whose triangle
/// group is ~child and whose sphere group is spheres[k] (group 0 of each kind is empty).
struct alignas(64) WideNode {
    float x[2 * wide_arity], y[2 * wide_arity], z[2 * wide_arity];
    std::int32_t child[wide_arity];
    std::int32_t spheres[wide_arity];
};

inline constexpr std::int32_t wide_empty = INT32_MIN;

/// Up to 8 triangles of one leaf as SoA rows a.x .. c.z (FoCG's a, b, c), with their global
/// ids. Lanes past `count` repeat the last triangle, so a full-width test needs no mask.
struct alignas(32) TriangleGroup {
    float v[9][wide_arity];  ///< rows ax, ay, az, bx, by, bz, cx, cy, cz
    std::int32_t id[wide_arity];
    std::int32_t count;
};

/// Up to 8 spheres of one leaf: rows cx, cy, cz, radius; padded like TriangleGroup.
struct alignas(32) SphereGroup {
    float v[4][wide_arity];
    std::int32_t id[wide_arity];
    std::int32_t count;
};

/// Per-node statistics of the wide tree (for `raylanes info` and the docs).
struct WideStats {
    std::size_t nodes = 0, leaves = 0, depth = 0;
    double mean_children = 0, triangle_lanes_used = 0, sphere_lanes_used = 0;
};

struct WideBvh {
    std::vector<WideNode> nodes;  ///< nodes[0] is the root (empty scene: no nodes)
    std::vector<TriangleGroup> triangles;
    std::vector<SphereGroup> spheres;
    int stack_size = 1;  ///< entries a traversal stack needs (7 per level + 1)
    float extent = 0;    ///< the root box's width + height + depth
    WideStats stats;
};

/// Collapses `bvh` (binary, leaves <= 8 primitives) into 8-wide nodes: each node takes its
/// children's children, the largest-area inner child first, until it has 8 (Embree's
/// BVHNBuilder collapse). Primitive ids as in Bvh: spheres first, then triangles.
[[nodiscard]] WideBvh collapse_bvh(const Bvh& bvh, const Spheres& spheres, const Triangles& triangles);

/// One line of wide-tree statistics for `raylanes info`.
[[nodiscard]] std::string describe_wide(const WideStats& stats);

}  // namespace rt
