// Binning a wavefront chunk: a stable counting sort of some of its slots by a small key (the
// material), so each bin's rays are contiguous in the permutation shading reads them through
// (pbrt-v4's per-material queues; render/wavefront.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "simd/isa_namespace.h"

namespace rt {
RT_ISA_BEGIN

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
