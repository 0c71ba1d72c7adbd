// Binning a wavefront chunk: a stable counting sort of some of its rays and their hits by a small
// key (the material), so each bin is contiguous (pbrt-v4's per-material queues; render/wavefront.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "render/queue.h"

namespace rt {
RT_ISA_BEGIN

/// Sorts the rays at chunk slots `slots` (ray start + s of `rays`, hit s of `hits`, key keys[s],
/// each key in [0, key_count)) into `sorted` and `sorted_hits` (slots 0 .. slots.size()):
/// ascending keys and, within a key, the order of `slots` (stable). Each ray is copied once.
/// `offsets` is scratch; on return (slots non-empty) offsets[k] is the end of bin k. Sets `sorted.size`.
RT_INLINE void bin_by_key(const std::int32_t* keys, std::size_t key_count, const RayQueue& rays, int start,
                          const std::vector<int>& slots, const HitQueue& hits, std::vector<int>& offsets,
                          RayQueue& sorted, HitQueue& sorted_hits) {
    sorted.size = int(slots.size());
    if (slots.empty()) return;
    offsets.assign(key_count + 1, 0);
    for (const int s : slots) ++offsets[std::size_t(keys[s]) + 1];
    for (std::size_t k = 0; k < key_count; ++k) offsets[k + 1] += offsets[k];
    for (const int s : slots) {
        const int to = offsets[std::size_t(keys[s])]++;
        copy_ray(rays, start + s, sorted, to);
        sorted_hits.t[std::size_t(to)] = hits.t[std::size_t(s)];
        sorted_hits.prim[std::size_t(to)] = hits.prim[std::size_t(s)];
    }
}

RT_ISA_END
}  // namespace rt
