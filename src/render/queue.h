// Wavefront queues: SoA arrays of path rays and shadow rays, pushed to with compaction (pbrt-v4 wavefront/workitems.h).
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/assert.h"
#include "render/path.h"
#include "simd/aligned.h"
#include "simd/compact.h"

// The fields of a queued ray, declared once: one line per field, X(element type, queue array,
// member of the ray struct). A queue's arrays, its reserve and every load, store, push and copy
// are expansions of these lists (an X-macro), so adding a field is adding a line.
#define RT_PATH_RAY_FIELDS(X) \
    X(float, ox, ray.org.x)   \
    X(float, oy, ray.org.y)   \
    X(float, oz, ray.org.z)   \
    X(float, dx, ray.dir.x)   \
    X(float, dy, ray.dir.y)   \
    X(float, dz, ray.dir.z)   \
    X(float, wr, weight.x)    \
    X(float, wg, weight.y)    \
    X(float, wb, weight.z)    \
    X(float, mr, medium.x)    \
    X(float, mg, medium.y)    \
    X(float, mb, medium.z)    \
    X(std::int32_t, pixel, pixel)

#define RT_SHADOW_RAY_FIELDS(X)  \
    X(float, ox, ray.org.x)      \
    X(float, oy, ray.org.y)      \
    X(float, oz, ray.org.z)      \
    X(float, dx, ray.dir.x)      \
    X(float, dy, ray.dir.y)      \
    X(float, dz, ray.dir.z)      \
    X(float, t_max, t_max)       \
    X(float, cr, contribution.x) \
    X(float, cg, contribution.y) \
    X(float, cb, contribution.z) \
    X(std::int32_t, pixel, pixel)

// What each operation makes of a line of a field list. Queue code expands a list with one of these
// (with `q`, `r`, `i`, ... in scope), so every field is handled in the list's order.
#define RT_QUEUE_ARRAY(type, name, member) simd::AlignedArray<type> name;
#define RT_QUEUE_RESET(type, name, member) name.reset(std::size_t(n));
#define RT_QUEUE_LOAD(type, name, member) r.member = simd::load<Float>(q.name.data() + i);
#define RT_QUEUE_STORE(type, name, member) simd::store<Float>(q.name.data() + i, r.member);
#define RT_QUEUE_PUSH(type, name, member) n = simd::compress_store<Float>(q.name.data() + at, r.member, keep);
#define RT_QUEUE_COPY(type, name, member) dst.name[t] = src.name[f];
#define RT_QUEUE_COUNT(type, name, member) +1

namespace rt {
RT_ISA_BEGIN

/// Path rays in SoA form, one array per field of RT_PATH_RAY_FIELDS: `size` rays live, room
/// for `capacity`.
// SIMD: every array is padded to the widest lane count plus one packet (simd/aligned.h), so the
// last packet of a queue loads whole and a compress-store may write a full packet past `size`.
struct RayQueue {
    RT_PATH_RAY_FIELDS(RT_QUEUE_ARRAY)
    int size = 0, capacity = 0;
    /// Number of fields: a queued ray takes this many 4-byte slots.
    static constexpr int fields = 0 RT_PATH_RAY_FIELDS(RT_QUEUE_COUNT);

    /// Reallocates every array for `n` rays (zeroed) and empties the queue. Cold (once per
    /// thread): GCC then keeps its 13 allocations out of line instead of spending the translation
    /// unit's inlining budget on them, which the shading loop needs (docs/benchmarks.md).
    [[gnu::cold]] void reserve(int n) {
        RT_PATH_RAY_FIELDS(RT_QUEUE_RESET)
        capacity = n;
        size = 0;
    }
};

/// Shadow rays in SoA form (origin, direction, segment end, the contribution they carry, their
/// pixel), one array per field of RT_SHADOW_RAY_FIELDS.
struct ShadowQueue {
    RT_SHADOW_RAY_FIELDS(RT_QUEUE_ARRAY)
    int size = 0, capacity = 0;
    /// Number of fields: a queued ray takes this many 4-byte slots.
    static constexpr int fields = 0 RT_SHADOW_RAY_FIELDS(RT_QUEUE_COUNT);

    /// Reallocates every array for `n` rays (zeroed) and empties the queue (cold: see RayQueue).
    [[gnu::cold]] void reserve(int n) {
        RT_SHADOW_RAY_FIELDS(RT_QUEUE_RESET)
        capacity = n;
        size = 0;
    }
};

/// Closest-hit results of a queue, index for index.
struct HitQueue {
    simd::AlignedArray<float> t;
    simd::AlignedArray<std::int32_t> prim;
    [[gnu::cold]] void reserve(int n) { t.reset(std::size_t(n)); prim.reset(std::size_t(n)); }
};

/// Path rays i .. i + lanes - 1 of `q` (i a multiple of the lane count), with t_min = 0.
template <class Float>
[[nodiscard]] inline PathRay<Float> load_ray(const RayQueue& q, int i) {
    PathRay<Float> r;
    RT_PATH_RAY_FIELDS(RT_QUEUE_LOAD)
    r.ray.t_min = Float(0.f);
    return r;
}

/// Shadow rays i .. i + lanes - 1 of `q` (i a multiple of the lane count), with t_min = 0.
template <class Float>
[[nodiscard]] inline ShadowRay<Float> load_shadow(const ShadowQueue& q, int i) {
    ShadowRay<Float> r;
    RT_SHADOW_RAY_FIELDS(RT_QUEUE_LOAD)
    r.ray.t_min = Float(0.f);
    return r;
}

/// Stores every lane of `r` at slots i .. i + lanes - 1 of `q`, live or not (no compaction).
template <class Float>
inline void store_rays(RayQueue& q, int i, const PathRay<Float>& r) {
    RT_PATH_RAY_FIELDS(RT_QUEUE_STORE)
}

/// Stores every lane of `r` at slots i .. i + lanes - 1 of `q`, live or not (no compaction).
template <class Float>
inline void store_rays(ShadowQueue& q, int i, const ShadowRay<Float>& r) {
    RT_SHADOW_RAY_FIELDS(RT_QUEUE_STORE)
}

/// Copies ray `from` of `src` to slot `to` of `dst` (one ray, every field: binning moves rays).
inline void copy_ray(const RayQueue& src, int from, RayQueue& dst, int to) {
    const auto f = std::size_t(from), t = std::size_t(to);
    RT_PATH_RAY_FIELDS(RT_QUEUE_COPY)
}

/// Appends the lanes of `r` in `keep` to `q`, in lane order (compaction). Returns how many.
// SIMD: each field is one compress-store (simd/compact.h: vcompressps at AVX-512, a table
// permute below it), so the kept lanes land contiguously without a branch per lane.
template <class Float>
inline int push(RayQueue& q, const PathRay<Float>& r, const simd::Mask<Float>& keep) {
    const int at = q.size;
    RT_ASSERT(at + simd::lanes<Float> <= q.capacity + simd::max_lanes);
    int n = 0;
    RT_PATH_RAY_FIELDS(RT_QUEUE_PUSH)
    q.size += n;
    return n;
}

/// Appends the lanes of `r` in `keep` to `q`, in lane order (compaction). Returns how many.
template <class Float>
inline int push(ShadowQueue& q, const ShadowRay<Float>& r, const simd::Mask<Float>& keep) {
    const int at = q.size;
    RT_ASSERT(at + simd::lanes<Float> <= q.capacity + simd::max_lanes);
    int n = 0;
    RT_SHADOW_RAY_FIELDS(RT_QUEUE_PUSH)
    q.size += n;
    return n;
}

RT_ISA_END
}  // namespace rt
