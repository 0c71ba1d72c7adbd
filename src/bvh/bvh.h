// Bounding volume hierarchy over all primitives of a scene: one binary tree, built with binned SAH
// (Wald 2007, "On fast construction of SAH-based bounding volume hierarchies"; PBRT 4e, 7.3).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "bvh/memory.h"
#include "geometry/box.h"

namespace rt {

/// A node: its box, and either two children (count == 0: children at `first` and `first + 1`)
/// or a leaf of `count` primitives `Bvh::prims[first .. first + count)`. `axis` is the split
/// axis, used to visit the nearer child first.
struct BvhNode {
    float lo[3], hi[3];
    std::int32_t first = 0;
    std::int16_t count = 0;
    std::int16_t axis = 0;
};

/// A tree's node array, in frame memory (bvh/memory.h).
using BvhNodes = std::vector<BvhNode, BuildAllocator<BvhNode>>;

/// Tree statistics for `raylanes info`.
struct BvhStats {
    std::size_t nodes = 0, leaves = 0, depth = 0, max_leaf = 0;
    double mean_leaf = 0, sah_cost = 0, build_seconds = 0;
};

/// One tree over the primitives of every kind together (one mixed tree: a scene of spheres on
/// a triangle floor needs both in every query, and one traversal is cheaper than two). The
/// tree sees only boxes: primitive i is the i-th box it was built from, its id (geometry/prim_id.h).
/// Boxes are padded outward slightly so that the box test is conservative: any ray a primitive
/// test accepts (in float) also passes the box tests above it, at every width.
struct Bvh {
    BvhNodes nodes;                   ///< nodes[0] is the root (empty tree: no nodes)
    std::vector<std::int32_t> prims;  ///< primitive ids in leaf order
    BvhStats stats;
};

/// Where a build gets its input: boxes(begin, end, out) writes the boxes of primitives
/// [begin, end) to out[0 .. end - begin). Called from several threads at once.
using BoxSource = std::function<void(std::size_t begin, std::size_t end, Box3* out)>;

/// Builds the tree over `count` primitives from their boxes, splitting by the boxes' centres
/// (both cores for large scenes). Leaves hold at most 8 primitives. bvh/wide.h builds one
/// over a scene's primitives.
[[nodiscard]] Bvh build_bvh(std::size_t count, const BoxSource& boxes, int threads = 2);

/// Human-readable statistics (one line per figure).
[[nodiscard]] std::string describe_bvh(const BvhStats& stats);

}  // namespace rt
