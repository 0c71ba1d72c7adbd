// Wavefront queues: SoA arrays of path rays and shadow rays, pushed to with compaction (pbrt-v4 wavefront/workitems.h).
#pragma once

#include "core/assert.h"
#include "render/path.h"
#include "simd/aligned.h"
#include "simd/compact.h"

namespace rt {

/// Path rays in SoA form: one array per field, `size` rays live, room for `capacity`.
struct RayQueue {
    simd::AlignedArray<float> ox, oy, oz, dx, dy, dz, wr, wg, wb, mr, mg, mb;
    simd::AlignedArray<std::int32_t> pixel;
    int size = 0, capacity = 0;

    void reserve(int n) {
        for (auto* a : {&ox, &oy, &oz, &dx, &dy, &dz, &wr, &wg, &wb, &mr, &mg, &mb}) a->reset(std::size_t(n));
        pixel.reset(std::size_t(n));
        capacity = n;
        size = 0;
    }
};

/// Shadow rays: origin, direction, segment end, the contribution they carry, their pixel.
struct ShadowQueue {
    simd::AlignedArray<float> ox, oy, oz, dx, dy, dz, t_max, cr, cg, cb;
    simd::AlignedArray<std::int32_t> pixel;
    int size = 0, capacity = 0;

    void reserve(int n) {
        for (auto* a : {&ox, &oy, &oz, &dx, &dy, &dz, &t_max, &cr, &cg, &cb}) a->reset(std::size_t(n));
        pixel.reset(std::size_t(n));
        capacity = n;
        size = 0;
    }
};

/// Closest-hit results of a queue, index for index.
struct HitQueue {
    simd::AlignedArray<float> t;
    simd::AlignedArray<std::int32_t> prim;
    void reserve(int n) { t.reset(std::size_t(n)); prim.reset(std::size_t(n)); }
};

RT_ISA_BEGIN

/// Path rays i .. i + lanes - 1 of `q` (i a multiple of the lane count).
template <class Float>
[[nodiscard]] inline PathRay<Float> load_ray(const RayQueue& q, int i) {
    PathRay<Float> r;
    r.ray.org = {simd::load<Float>(q.ox.data() + i), simd::load<Float>(q.oy.data() + i), simd::load<Float>(q.oz.data() + i)};
    r.ray.dir = {simd::load<Float>(q.dx.data() + i), simd::load<Float>(q.dy.data() + i), simd::load<Float>(q.dz.data() + i)};
    r.ray.t_min = Float(0.f);
    r.weight = {simd::load<Float>(q.wr.data() + i), simd::load<Float>(q.wg.data() + i), simd::load<Float>(q.wb.data() + i)};
    r.medium = {simd::load<Float>(q.mr.data() + i), simd::load<Float>(q.mg.data() + i), simd::load<Float>(q.mb.data() + i)};
    r.pixel = simd::load<Float>(q.pixel.data() + i);
    return r;
}

/// Copies ray `from` of `src` to slot `to` of `dst` (one ray, every field: binning moves rays).
inline void copy_ray(const RayQueue& src, int from, RayQueue& dst, int to) {
    const auto f = std::size_t(from), t = std::size_t(to);
    dst.ox[t] = src.ox[f]; dst.oy[t] = src.oy[f]; dst.oz[t] = src.oz[f];
    dst.dx[t] = src.dx[f]; dst.dy[t] = src.dy[f]; dst.dz[t] = src.dz[f];
    dst.wr[t] = src.wr[f]; dst.wg[t] = src.wg[f]; dst.wb[t] = src.wb[f];
    dst.mr[t] = src.mr[f]; dst.mg[t] = src.mg[f]; dst.mb[t] = src.mb[f];
    dst.pixel[t] = src.pixel[f];
}

/// Appends the lanes of `r` in `keep` to `q`, in lane order (compaction). Returns how many.
template <class Float>
inline int push(RayQueue& q, const PathRay<Float>& r, const simd::Mask<Float>& keep) {
    const int at = q.size;
    RT_ASSERT(at + simd::lanes<Float> <= q.capacity + simd::max_lanes);
    const auto put = [&](auto& array, const auto& v) { return simd::compress_store<Float>(array.data() + at, v, keep); };
    put(q.ox, r.ray.org.x); put(q.oy, r.ray.org.y); put(q.oz, r.ray.org.z);
    put(q.dx, r.ray.dir.x); put(q.dy, r.ray.dir.y); put(q.dz, r.ray.dir.z);
    put(q.wr, r.weight.x); put(q.wg, r.weight.y); put(q.wb, r.weight.z);
    put(q.mr, r.medium.x); put(q.mg, r.medium.y); put(q.mb, r.medium.z);
    const int n = put(q.pixel, r.pixel);
    q.size += n;
    return n;
}

/// Appends the lanes of `s` in `keep` to `q`.
template <class Float>
inline int push(ShadowQueue& q, const ShadowRay<Float>& s, const simd::Mask<Float>& keep) {
    const int at = q.size;
    const auto put = [&](auto& array, const auto& v) { return simd::compress_store<Float>(array.data() + at, v, keep); };
    put(q.ox, s.ray.org.x); put(q.oy, s.ray.org.y); put(q.oz, s.ray.org.z);
    put(q.dx, s.ray.dir.x); put(q.dy, s.ray.dir.y); put(q.dz, s.ray.dir.z);
    put(q.t_max, s.t_max);
    put(q.cr, s.contribution.x); put(q.cg, s.contribution.y); put(q.cb, s.contribution.z);
    const int n = put(q.pixel, s.pixel);
    q.size += n;
    return n;
}

template <class Float>
[[nodiscard]] inline ShadowRay<Float> load_shadow(const ShadowQueue& q, int i) {
    ShadowRay<Float> s;
    s.ray.org = {simd::load<Float>(q.ox.data() + i), simd::load<Float>(q.oy.data() + i), simd::load<Float>(q.oz.data() + i)};
    s.ray.dir = {simd::load<Float>(q.dx.data() + i), simd::load<Float>(q.dy.data() + i), simd::load<Float>(q.dz.data() + i)};
    s.ray.t_min = Float(0.f);
    s.t_max = simd::load<Float>(q.t_max.data() + i);
    s.contribution = {simd::load<Float>(q.cr.data() + i), simd::load<Float>(q.cg.data() + i), simd::load<Float>(q.cb.data() + i)};
    s.pixel = simd::load<Float>(q.pixel.data() + i);
    return s;
}

RT_ISA_END
}  // namespace rt
