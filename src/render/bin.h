// Binning by material: each hit's material key, whether a packet is already coherent (one
// material), and a stable counting sort of some of a wavefront chunk's slots by key, so each
// bin's rays are contiguous in the permutation shading reads them through (pbrt-v4's per-material
// queues; render/wavefront.h).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "render/scene_data.h"
#include "simd/lanes.h"

namespace rt {
RT_ISA_BEGIN

/// Material hit plus one per lane of the closest-hit ids `prim`; 0 for rays that escaped.
// SIMD: hardware gathers at AVX2 and AVX-512 (gather_lanes, simd/lanes.h): every lane's
// index is clamped into its column, so lanes of other kinds read a valid slot.
template <class Float>
[[nodiscard]] inline simd::Int<Float> material_key(const SceneData& scene, const simd::Int<Float>& prim) {
    using Int = simd::Int<Float>;
    const Int none(no_hit);
    const Int max_sphere(std::max<std::int32_t>(std::int32_t(scene.spheres->size()) - 1, 0));
    const Int max_tri(std::max<std::int32_t>(std::int32_t(scene.triangles->size()) - 1, 0));
    const simd::Mask<Float> on_sphere = is_kind<SphereKind, Float>(scene.ids, prim);  // geometry/prim_id.h
    Int material(0);
    if (!scene.sphere_material.empty())
        material = simd::gather_lanes<Float>(
            scene.sphere_material.data(),
            simd::select(on_sphere && simd::float_mask<Float>(prim != none),
                         simd::min(index_in_kind<SphereKind, Float>(scene.ids, prim), max_sphere), Int(0)));
    if (!scene.triangle_material.empty())
        material = simd::select(
            on_sphere, material,
            simd::gather_lanes<Float>(
                scene.triangle_material.data(),
                simd::max(simd::min(index_in_kind<TriangleKind, Float>(scene.ids, prim), max_tri), Int(0))));
    if (scene.ids.planes() != 0) {  // planes: ids after every bounded kind
        const simd::Mask<Float> on_plane = is_plane<Float>(scene.ids, prim);
        const Int max_plane(scene.ids.planes() - 1);
        material = simd::select(
            on_plane,
            simd::gather_lanes<Float>(scene.plane_material.data(),
                                      simd::max(simd::min(prim - Int(scene.ids.count()), max_plane), Int(0))),
            material);
    }
    return simd::select(simd::float_mask<Float>(prim == none), Int(0), material + Int(1));
}

/// Whether every lane holds lane 0's value (a full packet: no mask to test or skip).
template <class Float>
[[nodiscard]] RT_INLINE bool all_equal(const simd::Int<Float>& key) {
    return simd::all(simd::float_mask<Float>(key == simd::Int<Float>(simd::lane(key, 0))));
}

/// Whether the lanes of a full packet with closest-hit ids `prim` hit one material (or all
/// escaped): binning would leave such a packet as it is. The primitive first (one compare), the
/// material keys only when the primitives differ.
template <class Float>
[[nodiscard]] RT_INLINE bool one_material_full(const SceneData& scene, const simd::Int<Float>& prim) {
    return all_equal<Float>(prim) || all_equal<Float>(material_key<Float>(scene, prim));
}

/// Sorts the chunk slots `slots` (slot s has key keys[s], in [0, key_count)) into `order`:
/// order[0 .. slots.size()) lists them by ascending key and, within a key, in the order of
/// `slots` (stable). No ray moves: shading reads ray order[k] through the permutation.
/// `offsets` is scratch; on return (slots non-empty) offsets[k] is the end of bin k.
RT_INLINE void bin_by_key(const std::int32_t* keys, std::size_t key_count, const std::vector<int>& slots,
                          std::vector<int>& offsets, std::int32_t* order) {
    if (slots.empty()) return;
    offsets.assign(key_count + 1, 0);
    for (const int s : slots) ++offsets[std::size_t(keys[s]) + 1];
    for (std::size_t k = 0; k < key_count; ++k) offsets[k + 1] += offsets[k];
    for (const int s : slots) order[offsets[std::size_t(keys[s])]++] = s;
}

RT_ISA_END
}  // namespace rt
