// Splitting an OBJ polygon into triangles exactly as tinyobjloader 2.0 (rc10, without earcut) does, so meshes keep their triangles.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace rt {

/// Appends the triangles of the polygon `face` (0-based indices into `positions`, x y z per
/// vertex, every index in range, at least 4 of them) to `corners`, three indices each.
/// 4 vertices: split along the shorter diagonal (0-2 if |v2 - v0|^2 < |v3 - v1|^2, else 1-3).
/// More: tinyobjloader's ear clipping in the plane of the two axes its first corner picks,
/// which may give up on a concave polygon and emit fewer than n - 2 triangles (or none).
/// All in float, in tinyobjloader's order of operations. `budget` counts down the work done
/// (steps of the clipping loop, each weighted by the polygon's size); false, with `corners`
/// unchanged, when it would run out: the caller's bound on hostile polygons.
[[nodiscard]] bool triangulate_polygon(std::span<const std::uint32_t> face, const std::vector<float>& positions,
                                       std::vector<std::uint32_t>& corners, std::uint64_t& budget);

}  // namespace rt
