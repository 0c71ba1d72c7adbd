// The wavefront renderer: per tile, one SoA ray queue per bounce; each bounce intersects whole
// queues in full packets, sorts hits by material, traces a shadow queue, and compacts the surviving
// reflect/refract rays into the next queue, so lanes stay full (Laine, Karras, Aila 2013; pbrt-v4).
#pragma once

#include <algorithm>
#include <chrono>
#include <memory>

#include "render/queue.h"
#include "render/tile.h"

namespace rt {
RT_ISA_BEGIN

/// Rays processed per chunk of a queue. A chunk spawns at most 2 rays per ray, so a queue that
/// is flushed once it holds more than one chunk never exceeds 3 chunks (see `flush`).
inline constexpr int wavefront_chunk = 512;

/// Queues of one thread, reused from tile to tile (sized to stay in L2).
struct WavefrontQueues {
    std::vector<std::unique_ptr<RayQueue>> depth;  ///< ray queue per bounce, made on first use
    HitQueue hits;
    RayQueue sorted;                               ///< the chunk binned by material
    HitQueue sorted_hits;
    simd::AlignedArray<std::int32_t> key;          ///< material + 1 per ray (0: escaped)
    std::vector<int> offsets;
    ShadowQueue shadow;
    RayQueue staged;                          ///< spawned rays of a chunk before compaction
    simd::AlignedArray<std::int32_t> staged_keep;
    int lights = -1;

    RayQueue& at(int d) {
        while (depth.size() <= std::size_t(d)) {
            depth.push_back(std::make_unique<RayQueue>());
            depth.back()->reserve(3 * wavefront_chunk);
        }
        return *depth[std::size_t(d)];
    }
    void prepare(int light_count) {
        if (lights == light_count) return;
        hits.reserve(wavefront_chunk);
        sorted.reserve(wavefront_chunk);
        sorted_hits.reserve(wavefront_chunk);
        key.reset(wavefront_chunk);
        // Each of the (at most chunk / lanes + 4) packets of the bins stages two packets.
        staged.reserve(2 * (wavefront_chunk + 4 * simd::max_lanes));
        staged_keep.reset(std::size_t(2 * (wavefront_chunk + 4 * simd::max_lanes)));
        shadow.reserve(wavefront_chunk);
        lights = light_count;
    }
};

/// `Counters`: NoCounters, or the AOV counters (render/aov_counters.h).
template <class Float, class Counters = NoCounters>
class Wavefront {
public:
    Wavefront(const SceneData& scene, FilmTile& film, RenderCounters& counters, WavefrontQueues& q)
        : scene_(scene), film_(film), counters_(counters), q_(q) {}

    /// Camera rays for every sample of every pixel of the tile, queued a chunk at a time.
    void render_tile() {
        RayQueue& primary = q_.at(0);
        counters_.at(scene_.render.max_depth + 1);  // sized once: references into it stay valid
        for_each_primary_packet<Float>(scene_, film_, [&](const PathRay<Float>& rays, const simd::Mask<Float>& inside) {
            push(primary, rays, inside);
            if (primary.size >= wavefront_chunk) flush(0);
        });
        flush(0);
    }

private:
    using Clock = std::chrono::steady_clock;
    static double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

    /// Traces every ray queued at `depth`, chunk by chunk. Children go to depth + 1, which is
    /// flushed (depth first) whenever it holds more than a chunk: its size stays below 3 chunks.
    void flush(int depth) {
        RayQueue& q = q_.at(depth);
        for (int start = 0; start < q.size; start += wavefront_chunk) {
            bounce(depth, q, start, std::min(wavefront_chunk, q.size - start));
            if (depth < scene_.render.max_depth && q_.at(depth + 1).size > wavefront_chunk) flush(depth + 1);
        }
        q.size = 0;
        if (depth < scene_.render.max_depth && q_.at(depth + 1).size > 0) flush(depth + 1);
    }

    /// One bounce over rays [start, start + count) of `q`.
    void bounce(int depth, const RayQueue& q, int start, int count) {
        constexpr int w = simd::lanes<Float>;
        BounceStats& stats = counters_.at(depth);
        stats.rays += std::uint64_t(count);
        stats.lanes_live += std::uint64_t(count);
        stats.lanes_issued += std::uint64_t((count + w - 1) / w * w);

        // Intersect: the whole chunk in full packets; only the last one is partial.
        auto t0 = Clock::now();
        for (int i = 0; i < count; i += w) {
            const PathRay<Float> r = load_ray<Float>(q, start + i);
            if constexpr (counting<Counters>)
                Counters::template trace<Float>(r.pixel, simd::first_lanes<Float>(count - i), depth);
            const Hit<Float> h = intersect_closest<Float, Counters>(scene_, r.ray, simd::first_lanes<Float>(count - i));
            simd::store<Float>(q_.hits.t.data() + i, h.t);
            simd::store<Float>(q_.hits.prim.data() + i, h.prim);
        }
        stats.seconds_intersect += since(t0);

        // Bin by material: a counting sort of the chunk by key = material + 1 (0 = escaped), so
        // each material's rays are contiguous. Most packets then shade one material (fields
        // broadcast, not gathered); a packet straddling two materials is shaded under both masks.
        t0 = Clock::now();
        for (int i = 0; i < count; i += w)
            simd::store<Float>(q_.key.data() + i, material_key(simd::load<Float>(q_.hits.prim.data() + i)));
        const std::size_t keys = scene_.materials.type.size() + 1;
        q_.offsets.assign(keys + 1, 0);
        for (int i = 0; i < count; ++i) ++q_.offsets[std::size_t(q_.key[std::size_t(i)]) + 1];
        for (std::size_t k = 0; k < keys; ++k) q_.offsets[k + 1] += q_.offsets[k];
        RayQueue& sorted = q_.sorted;
        for (int i = 0; i < count; ++i) {
            const int to = q_.offsets[std::size_t(q_.key[std::size_t(i)])]++;
            copy_ray(q, start + i, sorted, to);
            q_.sorted_hits.t[std::size_t(to)] = q_.hits.t[std::size_t(i)];
            q_.sorted_hits.prim[std::size_t(to)] = q_.hits.prim[std::size_t(i)];
        }
        sorted.size = count;
        stats.seconds_compact += since(t0);

        // Shade: shadow rays go to the shadow queue; reflect/refract rays are staged as they come
        // out of the packets, with their masks (what packet mode would trace).
        // SIMD: no calls (timers included) inside the packet loops: every call spills the
        // vector registers, as the ABI makes them caller-saved.
        t0 = Clock::now();
        int staged = 0;
        for (int i = 0; i < sorted.size; i += w) {
            const simd::Mask<Float> live = simd::first_lanes<Float>(sorted.size - i);
            const PathRay<Float> r = load_ray<Float>(sorted, i);
            Hit<Float> h;
            h.t = simd::load<Float>(q_.sorted_hits.t.data() + i);
            h.prim = simd::load<Float>(q_.sorted_hits.prim.data() + i);
            const auto cast_shadow = [&](const ShadowRay<Float>& s, simd::Mask<Float> lit) {
                stats.shadow_rays += std::uint64_t(simd::popcount(lit));
                push(q_.shadow, s, lit);
                if (q_.shadow.size + w > q_.shadow.capacity) trace_shadows(stats);
            };
            const Spawned<Float> spawned = shade(scene_, r, h, depth, film_, cast_shadow, live);
            stage(staged, spawned.reflect, spawned.reflect_active);
            stage(staged + w, spawned.refract, spawned.refract_active);
            staged += 2 * w;
        }
        stats.seconds_shade += since(t0);

        // Compact the staged rays into the next queue: only live lanes survive.
        t0 = Clock::now();
        RayQueue& next = q_.at(std::min(depth + 1, scene_.render.max_depth));
        BounceStats& child = counters_.at(depth + 1);
        for (int i = 0; i < staged; i += w) {
            const simd::Mask<Float> keep = simd::float_mask<Float>(simd::load<Float>(q_.staged_keep.data() + i) != simd::Int<Float>(0));
            // Before compaction each branch with a live lane occupies a packet of its own.
            if (simd::any(keep)) child.lanes_uncompacted += std::uint64_t(w);
            push(next, load_ray<Float>(q_.staged, i), keep);
        }
        stats.seconds_compact += since(t0);
        trace_shadows(stats);
    }

    /// Stores a packet of spawned rays and its mask, uncompacted, at `at` in the staging queue.
    void stage(int at, const PathRay<Float>& r, const simd::Mask<Float>& keep) {
        RayQueue& q = q_.staged;
        const auto put = [&](simd::AlignedArray<float>& a, const Float& v) { simd::store<Float>(a.data() + at, v); };
        put(q.ox, r.ray.org.x); put(q.oy, r.ray.org.y); put(q.oz, r.ray.org.z);
        put(q.dx, r.ray.dir.x); put(q.dy, r.ray.dir.y); put(q.dz, r.ray.dir.z);
        put(q.wr, r.weight.x); put(q.wg, r.weight.y); put(q.wb, r.weight.z);
        put(q.mr, r.medium.x); put(q.mg, r.medium.y); put(q.mb, r.medium.z);
        simd::store<Float>(q.pixel.data() + at, r.pixel);
        simd::store<Float>(q_.staged_keep.data() + at, simd::select(keep, simd::Int<Float>(1), simd::Int<Float>(0)));
    }

    /// Material hit plus one per lane; 0 for rays that escaped.
    [[nodiscard]] simd::Int<Float> material_key(const simd::Int<Float>& prim) const {
        using Int = simd::Int<Float>;
        const Int none(no_hit);
        const Int max_sphere(std::max<std::int32_t>(std::int32_t(scene_.spheres->size()) - 1, 0));
        const Int max_tri(std::max<std::int32_t>(std::int32_t(scene_.triangles->size()) - 1, 0));
        const simd::Mask<Float> on_sphere = is_kind<SphereKind, Float>(scene_.ids, prim);  // geometry/prim_id.h
        Int material(0);
        if (!scene_.sphere_material.empty())
            material = simd::gather<Float>(
                scene_.sphere_material.data(),
                simd::select(on_sphere && simd::float_mask<Float>(prim != none),
                             simd::min(index_in_kind<SphereKind, Float>(scene_.ids, prim), max_sphere), Int(0)));
        if (!scene_.triangle_material.empty())
            material = simd::select(
                on_sphere, material,
                simd::gather<Float>(scene_.triangle_material.data(),
                                    simd::max(simd::min(index_in_kind<TriangleKind, Float>(scene_.ids, prim), max_tri),
                                              Int(0))));
        return simd::select(simd::float_mask<Float>(prim == none), Int(0), material + Int(1));
    }

    /// Any-hit tests for every queued shadow ray; unblocked ones add their contribution.
    void trace_shadows(BounceStats& stats) {
        constexpr int w = simd::lanes<Float>;
        const auto t0 = Clock::now();
        ShadowQueue& sq = q_.shadow;
        for (int i = 0; i < sq.size; i += w) {
            const simd::Mask<Float> live = simd::first_lanes<Float>(sq.size - i);
            const ShadowRay<Float> s = load_shadow<Float>(sq, i);
            if constexpr (counting<Counters>) Counters::template shadow<Float>(s.pixel, live);
            const simd::Mask<Float> blocked = occluded<Float, Counters>(scene_, s.ray, s.t_max, live);
            deposit(film_, s.pixel, s.contribution, live && !blocked);
        }
        sq.size = 0;
        stats.seconds_shadow += since(t0);
    }

    const SceneData& scene_;
    FilmTile& film_;
    RenderCounters& counters_;
    WavefrontQueues& q_;
};

/// The wavefront renderer over one tile.
template <class Float, class Counters = NoCounters>
void render_tile_wavefront(const SceneData& scene, FilmTile& film, RenderCounters& counters) {
    thread_local WavefrontQueues queues;  // per thread: no locks, no sharing
    queues.prepare(int(scene.lights.size()));
    Wavefront<Float, Counters>(scene, film, counters, queues).render_tile();
}

RT_ISA_END
}  // namespace rt
