// Binning a wavefront chunk: a stable counting sort of its rays and hits by a small key (the
// material), so each bin is contiguous (pbrt-v4's per-material queues; render/wavefront.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "render/queue.h"

namespace rt {
RT_ISA_BEGIN

/// Sorts rays [start, start + count) of `rays` and their hits (`hits[0 .. count)`) by
/// `keys[0 .. count)`, each in [0, key_count), into `sorted` and `sorted_hits` (slots 0 .. count):
/// ascending keys and, within a key, the order of `rays` (stable). `offsets` is scratch; on
/// return offsets[k] is the end of bin k. Sets `sorted.size = count`.
RT_INLINE void bin_by_key(const std::int32_t* keys, std::size_t key_count, const RayQueue& rays, int start, int count,
                       const HitQueue& hits, std::vector<int>& offsets, RayQueue& sorted, HitQueue& sorted_hits) {
    offsets.assign(key_count + 1, 0);
    for (int i = 0; i < count; ++i) ++offsets[std::size_t(keys[i]) + 1];
    for (std::size_t k = 0; k < key_count; ++k) offsets[k + 1] += offsets[k];
    for (int i = 0; i < count; ++i) {
        const int to = offsets[std::size_t(keys[i])]++;
        copy_ray(rays, start + i, sorted, to);
        sorted_hits.t[std::size_t(to)] = hits.t[std::size_t(i)];
        sorted_hits.prim[std::size_t(to)] = hits.prim[std::size_t(i)];
    }
    sorted.size = count;
}

RT_ISA_END
}  // namespace rt
