// Wavefront queues: SoA arrays of path rays and shadow rays, pushed to with compaction (pbrt-v4 wavefront/workitems.h).
#pragma once

#include <immintrin.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <type_traits>

#include "core/assert.h"
#include "core/frame_memory.h"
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

// What a field list makes of each of its lines: an array, a count, and a visit of the array with
// the ray member it holds (`f(q.name, r.member)`), or with the same array of another queue, in the list's order.
#define RT_QUEUE_ARRAY(type, name, member) QueueArray<type> name;
#define RT_QUEUE_COUNT(type, name, member) +1
#define RT_QUEUE_VISIT(type, name, member) f(q.name, r.member);
#define RT_QUEUE_VISIT_ARRAY(type, name, member) f(q.name);
#define RT_QUEUE_VISIT_PAIR(type, name, member) f(q.name, r.name);

// The arrays of one field list (`list`) for rays of type `ray_template<Float>`, with the
// visits every queue operation is written with (arrays with ray members, arrays alone, arrays
// of two queues).
#define RT_QUEUE_FIELDS(struct_name, ray_template, list)                                  \
    struct struct_name {                                                                  \
        template <class Float>                                                            \
        using Ray = ray_template<Float>;                                                  \
        list(RT_QUEUE_ARRAY)                                                              \
        static constexpr int fields = 0 list(RT_QUEUE_COUNT);                             \
        template <class Q, class R, class F>                                              \
        RT_INLINE static void each(Q& q, R& r, F&& f) { list(RT_QUEUE_VISIT) }            \
        template <class Q, class F>                                                       \
        RT_INLINE static void each_array(Q& q, F&& f) { list(RT_QUEUE_VISIT_ARRAY) }      \
        template <class Q, class R, class F>                                              \
        RT_INLINE static void each_pair(Q& q, R& r, F&& f) { list(RT_QUEUE_VISIT_PAIR) }  \
    };

namespace rt {

/// A queue's array: zeroed, 64-byte aligned, padded like simd::AlignedArray (the widest packet
/// plus one of slack), its memory either its own or carved from a FrameArena (a thread's
/// wavefront queues: one huge page instead of ~100 first touches of 4 KiB pages).
template <class T>
class QueueArray {
public:
    /// Makes room for `capacity` elements (padded), all zero, from `arena` when given (the
    /// arena's memory stays taken until the arena goes), else its own allocation.
    void reset(std::size_t capacity, FrameArena* arena = nullptr) {
        const std::size_t n = simd::padded(capacity) + simd::max_lanes;
        T* p;
        if (arena != nullptr) {
            p = static_cast<T*>(arena->take(n * sizeof(T)));
            own_.reset();
        } else {
            own_.reset(static_cast<T*>(simd::allocate_aligned(n * sizeof(T), 64)));
            p = own_.get();
        }
        std::memset(p, 0, n * sizeof(T));
        data_ = p;
        capacity_ = n;
    }
    [[nodiscard]] T* data() { return data_; }
    [[nodiscard]] const T* data() const { return data_; }
    [[nodiscard]] T& operator[](std::size_t i) { return data_[i]; }
    [[nodiscard]] const T& operator[](std::size_t i) const { return data_[i]; }
    [[nodiscard]] std::size_t capacity() const { return capacity_; }

private:
    struct Free {
        void operator()(T* p) const { std::free(p); }
    };
    std::unique_ptr<T, Free> own_;
    T* data_ = nullptr;
    std::size_t capacity_ = 0;
};

RT_ISA_BEGIN

RT_QUEUE_FIELDS(PathRayFields, PathRay, RT_PATH_RAY_FIELDS)
RT_QUEUE_FIELDS(ShadowRayFields, ShadowRay, RT_SHADOW_RAY_FIELDS)

/// Rays in SoA form, one array per field of a field list (`Fields`: PathRayFields,
/// ShadowRayFields): `size` rays live, room for `capacity`.
// SIMD: every array is padded to the widest lane count plus one packet (simd/aligned.h), so the
// last packet of a queue loads whole and a compress-store may write a full packet past `size`.
template <class Fields>
struct Queue : Fields {
    int size = 0, capacity = 0;

    /// Reallocates every array for `n` rays (zeroed) and empties the queue. Cold (once per
    /// thread): GCC then keeps its allocations out of line instead of spending the translation
    /// unit's inlining budget on them, which the shading loop needs (docs/benchmarks.md).
    /// From `arena` when given (QueueArray).
    [[gnu::cold]] void reserve(int n, FrameArena* arena = nullptr) {
        Fields::each_array(*this, [n, arena](auto& a) { a.reset(std::size_t(n), arena); });
        capacity = n;
        size = 0;
    }
};

/// Path rays (origin, direction, throughput, medium, pixel): RT_PATH_RAY_FIELDS.
using RayQueue = Queue<PathRayFields>;
/// Shadow rays (origin, direction, segment end, the contribution they carry, their pixel):
/// RT_SHADOW_RAY_FIELDS.
using ShadowQueue = Queue<ShadowRayFields>;

/// Closest-hit results of a queue, index for index.
struct HitQueue {
    QueueArray<float> t;
    QueueArray<std::int32_t> prim;
    [[gnu::cold]] void reserve(int n, FrameArena* arena = nullptr) {
        t.reset(std::size_t(n), arena);
        prim.reset(std::size_t(n), arena);
    }
};

/// Rays i .. i + lanes - 1 of `q` (i a multiple of the lane count), with t_min = 0.
template <class Float, class Fields>
[[nodiscard]] RT_INLINE typename Fields::template Ray<Float> load_rays(const Queue<Fields>& q, int i) {
    typename Fields::template Ray<Float> r;
    Fields::each(q, r, [i](const auto& a, auto& m) RT_INLINE_LAMBDA { m = simd::load<Float>(a.data() + i); });
    r.ray.t_min = Float(0.f);
    return r;
}

/// Path rays i .. i + lanes - 1 of `q` (load_rays of a RayQueue).
template <class Float>
[[nodiscard]] RT_INLINE PathRay<Float> load_ray(const RayQueue& q, int i) { return load_rays<Float>(q, i); }

/// Shadow rays i .. i + lanes - 1 of `q` (load_rays of a ShadowQueue).
template <class Float>
[[nodiscard]] RT_INLINE ShadowRay<Float> load_shadow(const ShadowQueue& q, int i) { return load_rays<Float>(q, i); }

using simd::gather_lanes;  // the hardware gathers (simd/lanes.h)

/// The rays of `q` at slots `slot` (one per lane, each < q.capacity), with t_min = 0.
template <class Float, class Fields>
[[nodiscard]] RT_INLINE typename Fields::template Ray<Float> gather_rays(const Queue<Fields>& q,
                                                                         const simd::Int<Float>& slot) {
    typename Fields::template Ray<Float> r;
    Fields::each(q, r, [&slot](const auto& a, auto& m) RT_INLINE_LAMBDA { m = gather_lanes<Float>(a.data(), slot); });
    r.ray.t_min = Float(0.f);
    return r;
}

/// Stores every lane of `r` at slots i .. i + lanes - 1 of `q`, live or not (no compaction).
template <class Float, class Fields>
RT_INLINE void store_rays(Queue<Fields>& q, int i, const typename Fields::template Ray<Float>& r) {
    Fields::each(q, r, [i](auto& a, const auto& m) RT_INLINE_LAMBDA { simd::store<Float>(a.data() + i, m); });
}

/// Copies ray `from` of `src` to slot `to` of `dst` (one ray, every field: binning moves rays).
template <class Fields>
RT_INLINE void copy_ray(const Queue<Fields>& src, int from, Queue<Fields>& dst, int to) {
    const auto f = std::size_t(from), t = std::size_t(to);
    Fields::each_pair(src, dst, [f, t](const auto& a, auto& b) RT_INLINE_LAMBDA { b[t] = a[f]; });
}

/// Appends the lanes of `r` in `keep` to `q`, in lane order (compaction). Returns how many.
// SIMD: each field is one compress-store (simd/compact.h: vcompressps at AVX-512, a table
// permute below it), so the kept lanes land contiguously without a branch per lane.
template <class Fields, class R>
RT_INLINE int push(Queue<Fields>& q, const R& r, const simd::Mask<typename R::float_type>& keep) {
    using Float = typename R::float_type;
    const int at = q.size;
    RT_ASSERT(at + simd::lanes<Float> <= q.capacity + simd::max_lanes);
    int n = 0;
    Fields::each(q, r, [&](auto& a, const auto& m) RT_INLINE_LAMBDA { n = simd::compress_store<Float>(a.data() + at, m, keep); });
    q.size += n;
    return n;
}

RT_ISA_END
}  // namespace rt
