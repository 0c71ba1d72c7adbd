// Leaf groups: up to 8 primitives of one kind as SoA rows, the unit a BVH leaf is tested in.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rt {

/// Primitives per leaf group. SIMD: one AVX2 register, half an AVX-512 one, two SSE ones.
inline constexpr int group_lanes = 8;

/// Up to 8 primitives of kind `Kind` as rows (`Kind::rows` of them, one value per primitive in
/// each), with their ids. Lanes past `count` repeat the last primitive (see `pad`), so a
/// full-width test needs no mask.
template <class Kind>
struct alignas(32) LeafGroup {
    float v[Kind::rows][group_lanes];
    std::int32_t id[group_lanes];
    std::int32_t count = 0;
};

/// Appends primitive `i` of `arrays`, with id `id`, to a group that is not full.
template <class Kind>
void add_to_group(LeafGroup<Kind>& g, const typename Kind::Arrays& arrays, std::size_t i, std::int32_t id) {
    float row[Kind::rows];
    Kind::rows_of(arrays, i, row);
    for (int r = 0; r < Kind::rows; ++r) g.v[r][g.count] = row[r];
    g.id[g.count++] = id;
}

/// Fills the lanes past `count` with the last primitive: the same (t, id) twice changes no
/// answer of a closest-hit or any-hit test.
template <class Kind>
void pad_group(LeafGroup<Kind>& g) {
    for (int k = g.count; k > 0 && k < group_lanes; ++k) {
        for (auto& r : g.v) r[k] = r[g.count - 1];
        g.id[k] = g.id[g.count - 1];
    }
}

}  // namespace rt
