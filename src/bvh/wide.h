// The wide BVH the renderer traverses: the binary SAH tree collapsed into 8-child nodes whose
// child boxes are stored as SoA rows, so one SIMD slab test answers "which children does this
// ray reach" (Wald, Benthin, Boulos 2008, "Getting rid of packets"; Embree's BVH8), and leaves
// whose primitives are SoA groups, one per kind, tested one ray against a group of lanes.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <tuple>
#include <vector>

#include "bvh/bvh.h"
#include "geometry/kinds.h"

namespace rt {

/// Children per node, as many as primitives per leaf group (geometry/leaf_group.h).
inline constexpr int wide_arity = group_lanes;

/// An 8-child node. SIMD: per axis, the 8 children's low planes then their high planes, so a
/// ray picks its near plane row with one offset (lo + 8 if the direction is negative). Unused
/// child slots, which follow the used ones, hold an inverted box (lo = +1e30, hi = -1e30) that
/// no slab test accepts, and child == `wide_empty`. A child >= 0 is a node index; a child < 0 is a leaf: ~child is its
/// group of the last kind of PrimitiveKinds, group[j][k] its group of kind j (group 0 of each
/// kind is empty).
struct alignas(64) WideNode {
    float x[2 * wide_arity], y[2 * wide_arity], z[2 * wide_arity];
    std::int32_t child[wide_arity];
    std::int32_t group[kind_count - 1][wide_arity];
};

inline constexpr std::int32_t wide_empty = INT32_MIN;

/// The groups of one leaf, one index per kind (in PrimitiveKinds order; 0: none of the kind).
using LeafGroups = std::array<std::int32_t, kind_count>;

/// Per-node statistics of the wide tree (for `raylanes info` and the docs).
struct WideStats {
    std::size_t nodes = 0, leaves = 0, depth = 0;
    double mean_children = 0;
    std::array<double, kind_count> lanes_used{};  ///< per kind: share of its groups' lanes holding a primitive
};

template <class K>
using GroupsOf = std::vector<LeafGroup<K>>;

struct WideBvh {
    std::vector<WideNode> nodes;  ///< nodes[0] is the root (empty scene: no nodes)
    PrimitiveKinds::Each<GroupsOf> groups;  ///< per kind, its leaf groups
    int stack_size = 1;  ///< entries a traversal stack needs (7 per level + 1)
    float extent = 0;    ///< the root box's width + height + depth
    WideStats stats;

    /// The leaf groups of kind `K`.
    template <class K>
    [[nodiscard]] const GroupsOf<K>& groups_of() const {
        return std::get<kind_ordinal<K>>(groups);
    }
};

/// The binary tree over every primitive of `set`, in id order (geometry/prim_id.h).
[[nodiscard]] Bvh build_bvh(const PrimitiveSet& set, int threads = 2);

/// Collapses `bvh` (binary, leaves <= 8 primitives), built over `set`, into 8-wide nodes: each
/// node takes its children's children, the largest-area inner child first, until it has 8
/// (Embree's BVHNBuilder collapse). Leaves are packed by the kinds' traits. `threads` > 1 collapses
/// the root's subtrees of a large tree on two threads; the result does not depend on it.
[[nodiscard]] WideBvh collapse_bvh(const Bvh& bvh, const PrimitiveSet& set, int threads = 1);

/// One line of wide-tree statistics for `raylanes info`.
[[nodiscard]] std::string describe_wide(const WideStats& stats);

}  // namespace rt
