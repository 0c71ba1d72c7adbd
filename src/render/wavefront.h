// The wavefront renderer: per tile, one SoA ray queue per bounce; each bounce runs named stages
// over a chunk of a queue (intersect in full packets, bin by material, shade, compact the surviving
// reflect/refract rays into the next queue, trace the shadow queue), so lanes stay full
// (Laine, Karras, Aila 2013; pbrt-v4 wavefront/integrator.cpp; docs/design-notes.md). Only what
// diverges is queued (Afra et al. 2016): coherent camera packets are traced and shaded by packet
// mode's own loop (render/camera_bounce.h), and all-lit shadow packets and full packets of
// spawned rays are traced straight from registers.
#pragma once

#include <algorithm>
#include <chrono>
#include <memory>

#include "render/bin.h"
#include "render/camera_bounce.h"
#include "render/queue.h"
#include "render/stats.h"

namespace rt {
RT_ISA_BEGIN

/// Rays processed per chunk of a queue. A chunk spawns at most 2 rays per ray, so a queue that
/// is flushed once it holds more than one chunk never exceeds 3 chunks (see `flush`).
inline constexpr int wavefront_chunk = 512;

/// The fewest 8-wide nodes over which the wavefront traces its queues at depth >= 1 by the stream
/// traversal (bvh/stream.h). The stream shares node tests between the rays of a set; over a tree
/// of a few nodes a packet's walk is a few node tests already, and the stream's per-node ray lists
/// cost more than they share, and its full packets can no longer be traced at once (trace_full):
/// 07_dielectric (72 triangles, 4 spheres: 5 nodes) ran 5% more instructions than without it and
/// 10% more CPU time (docs/benchmarks.md, "Wavefront, session 8"). Not swept: no scene in scenes/
/// lies between 5 and 192 nodes with more triangles than spheres; 64 is packet_bounds_min_nodes's
/// value (bvh/packet_plan.h), the size from which packet bounds pay.
inline constexpr std::size_t stream_min_nodes = 64;

/// Whether the wavefront traces `scene`'s queues at depth >= 1 by the stream traversal: a scene
/// where it pays by kind (stream_scene, render/intersect.h) over a tree of at least
/// stream_min_nodes nodes.
[[nodiscard]] inline bool stream_queues(const SceneData& scene) {
    return stream_scene(scene) && scene.wide.nodes.size() >= stream_min_nodes;
}

/// The fewest lanes at which the wavefront shades every camera packet of a scene of one material
/// type in place (bin_camera_packets).
inline constexpr int in_place_camera_lanes = 16;

/// Whether the wavefront bins `scene`'s mixed camera packets (queues them, sorts them by
/// material) at `lanes` lanes, rather than shading every camera packet where it is traced, as
/// packet mode does. One material: nothing to bin. At 16 lanes (AVX-512), a scene whose
/// materials are all of one type: shade() runs the same branch for every lane of such a packet
/// (render/path.h), so binning saves only its parameter gathers and costs its own (a queued packet
/// is 15 compress-stores, 15 gathers and its keys): 09_no_supersampling's wavefront 4.5-5 % less
/// CPU, 10_supersampling's 3.2-3.3 % (docs/benchmarks.md, "Wavefront, session 8, round 2"). Not
/// where triangles carry shading normals: there shade() gathers 18 columns more per packet, and
/// binning, which packs the mixed rays into fewer packets, paid (smooth_normals 2-3 % less CPU
/// binned). At 8 lanes and below the binned packets run fewer instructions: they bin as before.
[[nodiscard]] inline bool bin_camera_packets(const SceneData& scene, int lanes) {
    const std::vector<std::int32_t>& type = scene.materials.type;
    if (type.size() <= 1) return false;
    if (lanes < in_place_camera_lanes) return true;
    if (scene.shading_normals != nullptr && !scene.shading_normals->empty()) return true;
    return std::any_of(type.begin(), type.end(), [&](std::int32_t t) { return t != type.front(); });
}

/// Queues of one thread, reused from tile to tile (sized to stay in L2).
struct WavefrontQueues {
    /// The arrays below but the shadow queue, each sized once per thread, are carved from it: a
    /// huge page (a 2 MiB frame block) rather than up to ~100 fresh 4 KiB pages, each a
    /// first-touch fault of 5-17 us on the VMs we measure on (docs/benchmarks.md, "Wavefront
    /// memory, session 9, round 2").
    FrameArena arena;
    std::vector<std::unique_ptr<RayQueue>> depth;  ///< ray queue per bounce, made on first use
    HitQueue hits;                                 ///< closest hits of the chunk being traced (depth >= 1)
    HitQueue primary_hits;                         ///< closest hits of the queued camera rays
    QueueArray<std::int32_t> key;                  ///< material + 1 per ray (0: escaped)
    std::vector<int> mixed;                        ///< chunk slots of the rays in mixed packets
    QueueArray<std::int32_t> order;                ///< the mixed slots binned by key (render/bin.h)
    std::vector<int> offsets;
    ShadowQueue shadow;
    /// Stands for the queues a tile never pushes to (never sized, always empty): made once per
    /// thread, not once per tile.
    RayQueue unused;
    int lights = -1;
    bool binning = false;  ///< hits, key, order and mixed are sized (prepare_binning)
    bool camera = false;   ///< primary_hits is sized (prepare_camera)

    /// The queue of bounce `d`: the camera rays' (d = 0) holds at most one chunk (it is
    /// traced whenever the next packet would not fit), a deeper one up to three (see flush).
    /// Queue 0 is sized by camera_queue() only: a thread that never queues a camera ray (a
    /// scene of one material) never allocates or zeroes it. It is read through at(0) only after
    /// camera_queue() (after_intersect at depth 0 runs on queued camera rays).
    RayQueue& at(int d) {
        while (depth.size() <= std::size_t(d)) {
            depth.push_back(std::make_unique<RayQueue>());
            if (depth.size() > 1) depth.back()->reserve(3 * wavefront_chunk, &arena);
        }
        return *depth[std::size_t(d)];
    }
    /// Queue 0, sized on first use.
    RayQueue& camera_queue() {
        RayQueue& q = at(0);
        if (q.capacity == 0) q.reserve(wavefront_chunk, &arena);
        return q;
    }
    /// Readies the queues for a scene of `light_count` lights: the shadow queue holds no ray of
    /// another scene (its size does not depend on the scene's lights).
    void prepare(int light_count) {
        if (lights == light_count) return;
        shadow.size = 0;
        lights = light_count;
    }
    /// Sizes the shadow queue on first use, once per thread. Not from the arena: a scene of one
    /// material and no bounces needs this queue alone (23 KB, 6 pages), and a fresh huge page
    /// would cost it more (zeroing 2 MiB, ~125 us) than its faults. A thread whose tiles queue no
    /// camera packet and spawn no ray never sizes it: the camera loop traces every shadow packet
    /// at once (render/camera_bounce.h).
    void prepare_shadows() {
        if (shadow.capacity == 0) shadow.reserve(wavefront_chunk);
    }
    /// Sizes, on first use, what binning and tracing a chunk take: a thread whose tiles never
    /// bin (one material, no ray spawned) never allocates or zeroes them.
    void prepare_binning() {
        if (binning) return;
        hits.reserve(wavefront_chunk, &arena);
        key.reset(wavefront_chunk, &arena);
        order.reset(wavefront_chunk, &arena);
        mixed.reserve(wavefront_chunk);
        binning = true;
    }
    /// Sizes, on first use, the queued camera rays' hits (and binning's arrays).
    void prepare_camera() {
        prepare_binning();
        if (camera) return;
        primary_hits.reserve(wavefront_chunk, &arena);
        camera = true;
    }
};

/// `Counters`: NoCounters, or the AOV counters (render/aov_counters.h).
template <class Float, class Counters = NoCounters>
class Wavefront {
public:
    Wavefront(const SceneData& scene, FilmTile& film, RenderCounters& counters, WavefrontQueues& q)
        : scene_(scene), film_(film), counters_(counters), q_(q),
          stream_queues_(!simd::is_scalar<Float> && !counting<Counters> && stream_queues(scene)),
          bin_camera_(bin_camera_packets(scene, simd::lanes<Float>)) {}

    /// Generate, intersect and, where a camera packet is coherent, shade it: the camera rays of
    /// every sample of every pixel of the tile are traced and shaded packet by packet by the loop
    /// packet mode runs (trace_camera_packets, render/camera_bounce.h); only what diverges comes
    /// here: the rays a shaded packet spawns go to the depth-1 queue (or, all lanes live, are
    /// traced at once: trace_full), and the packets that are not coherent (a tile's edges, mixed
    /// materials) are queued with their hits, each full chunk of them running the rest of its
    /// bounce (binned by material, shaded, its shadow queue traced).
    void render_tile() {
        // In a scene of one material (or, at 16 lanes, of one material type: bin_camera_packets)
        // no camera ray is queued: queue 0 stays unmade (`unused`, never pushed to, holds
        // nothing); where no camera packet spawns a ray (max_depth 0, matte surfaces) neither
        // are the deeper queues, binning's arrays or the shadow queue (Camera::spawn).
        RayQueue& unused = q_.unused;
        if (bin_camera_) {
            q_.prepare_camera();
            q_.prepare_shadows();  // the queued camera packets' partly lit shadow packets
        }
        counters_.at(scene_.render.max_depth + 1);  // sized once: references into it stay valid
        Camera camera(*this, bin_camera_ ? q_.camera_queue() : unused);
        // Time in the camera loop, less the shadow queue's (timed as itself), counts as intersect.
        clock_.start(counters_.at(0).seconds_intersect);
        trace_camera_packets<Float, Counters>(scene_, film_, counters_, camera);
        camera.drain(camera.primary.size > 0, 0);  // its lap ends the tile's last stage
        RT_ASSERT(!pending(0));  // every queue traced: no ray carries over into the next tile
    }

private:
    static constexpr int w = simd::lanes<Float>;

    /// The wavefront's camera sink (render/camera_bounce.h): incoherent camera packets queued
    /// with their hits in `primary` (binned when a chunk is full), spawned rays into the depth-1
    /// queue, which is traced whenever it holds more than a chunk. That queue, binning's arrays
    /// and the shadow queue are sized when the first ray is spawned: a thread whose camera
    /// packets spawn nothing never touches them (their first touches cost a fresh 2 MiB block).
    class Camera final : public CameraSink<Float> {
    public:
        Camera(Wavefront& wf, RayQueue& primary)
            : CameraSink<Float>(wf.bin_camera_), primary(primary), wf_(wf), first_stats_(wf.counters_.at(1)) {}

        void queue(const PathRay<Float>& rays, const Hit<Float>& hit, const simd::Mask<Float>& inside) override {
            // SIMD: compacted, so a chunk of them is traced in full packets.
            const int at = primary.size;
            push(primary, rays, inside);
            simd::compress_store<Float>(wf_.q_.primary_hits.t.data() + at, hit.t, inside);
            simd::compress_store<Float>(wf_.q_.primary_hits.prim.data() + at, hit.prim, inside);
            if (primary.size + w > wavefront_chunk) drain(true, wavefront_chunk);
        }
        void spawn(const PathRay<Float>& rays, const simd::Mask<Float>& keep) override {
            if (first_ == nullptr) {
                wf_.q_.prepare_binning();
                wf_.q_.prepare_shadows();
                first_ = &wf_.q_.at(1);
            }
            wf_.spawn(rays, keep, 1, *first_, first_stats_);
            if (first_->size > wavefront_chunk) drain(false, wavefront_chunk);
        }
        /// Ends a stretch of the camera loop: the shadow queue, then the queued camera rays'
        /// bounce (`chunk`), then depth 1 if it holds more than `keep` rays (`keep` 0: any ray
        /// queued at depth 1 or deeper).
        void drain(bool chunk, int keep) {
            BounceStats& stats = wf_.counters_.at(0);
            wf_.trace_shadows(wf_.q_.shadow, stats, false);
            if (chunk) {
                wf_.after_intersect(0, primary, 0, primary.size, wf_.q_.primary_hits);
                primary.size = 0;
                // Their spawned rays went to the depth-1 queue (made by after_intersect).
                if (wf_.scene_.render.max_depth > 0) first_ = &wf_.q_.at(1);
            }
            // pending(1): a queue at depth 1 or below holds rays (made by this tile or an earlier one).
            if (wf_.scene_.render.max_depth > 0 &&
                ((first_ != nullptr && first_->size > keep) || (keep == 0 && wf_.pending(1))))
                wf_.flush(1);
            wf_.clock_.lap(stats.seconds_intersect);
        }

        RayQueue& primary;  ///< the queued camera rays (depth 0)

    private:
        Wavefront& wf_;
        RayQueue* first_ = nullptr;  ///< the depth-1 queue, once a ray is spawned
        BounceStats& first_stats_;
    };

    /// The --stats stage times (docs/stats.md) as laps of one stopwatch: one stage runs at a
    /// time, and one clock read ends it and starts the next (a read costs 30-80 ns on a
    /// virtual machine's clock, and a tile switches stage some 70 times per 1000 rays).
    class StageClock {
    public:
        /// Starts timing into `seconds`.
        void start(double& seconds) {
            running_ = &seconds;
            t0_ = std::chrono::steady_clock::now();
        }
        /// Adds the time since the last lap to the running stage, and runs `next` from now.
        void lap(double& next) {
            const auto now = std::chrono::steady_clock::now();
            *running_ += std::chrono::duration<double>(now - t0_).count();
            t0_ = now;
            running_ = &next;
        }
        /// The running stage's seconds (to come back to after a nested stage).
        [[nodiscard]] double& running() const { return *running_; }

    private:
        double* running_ = nullptr;
        std::chrono::steady_clock::time_point t0_;
    };

    /// Traces every ray queued at `depth` (>= 1), chunk by chunk. Children go to depth + 1, which
    /// is flushed (depth first) whenever it holds more than a chunk: its size stays below 3 chunks.
    void flush(int depth) {
        RayQueue& q = q_.at(depth);
        for (int start = 0; start < q.size; start += wavefront_chunk) {
            const int count = std::min(wavefront_chunk, q.size - start);
            BounceStats& stats = counters_.at(depth);
            count_issued(stats, count);
            clock_.lap(stats.seconds_intersect);
            intersect_chunk(q, start, count, depth, q_.hits);
            after_intersect(depth, q, start, count, q_.hits);
            if (depth < scene_.render.max_depth && q_.at(depth + 1).size > wavefront_chunk) flush(depth + 1);
        }
        q.size = 0;
        if (depth < scene_.render.max_depth && pending(depth + 1)) flush(depth + 1);
    }

    /// Whether the queue at `depth` or a deeper one holds rays (trace_full queues rays two or
    /// more bounces below the chunk being shaded).
    [[nodiscard]] bool pending(int depth) const {
        const auto last = std::min(q_.depth.size(), std::size_t(scene_.render.max_depth) + 1);
        for (auto d = std::size_t(depth); d < last; ++d)
            if (q_.depth[d]->size > 0) return true;
        return false;
    }

    /// The bounce of rays [start, start + count) of `q` after their closest hits are in `hits`:
    /// material keys and binning, shading, then the shadow queue, each timed under its --stats
    /// name (binning counts as compaction; compaction itself runs inside shading).
    void after_intersect(int depth, const RayQueue& q, int start, int count, const HitQueue& hits) {
        BounceStats& stats = counters_.at(depth);
        RayQueue& next = q_.at(std::min(depth + 1, scene_.render.max_depth));
        BounceStats& child = counters_.at(depth + 1);
        clock_.lap(stats.seconds_compact);
        bin_mixed(count, hits);
        clock_.lap(stats.seconds_shade);
        shade_chunk(q, start, count, hits, depth, stats, next, child);
        trace_shadows(q_.shadow, stats, false);
    }

    /// Rays searched at this depth and the lanes their packets issue (only the last one is partial).
    RT_INLINE static void count_issued(BounceStats& stats, int count) {
        stats.rays += std::uint64_t(count);
        stats.lanes_live += std::uint64_t(count);
        stats.lanes_issued += std::uint64_t((count + w - 1) / w * w);
    }

    /// Intersect: closest hits of rays [start, start + count) of `q` into hits[0 .. count).
    RT_INLINE void intersect_chunk(const RayQueue& q, int start, int count, int depth, HitQueue& hits) const {
        // SIMD: in a scene where the stream pays (stream_queues above), a chunk of
        // at least stream_chunk_min rays goes through the stream traversal (bvh/stream.h) as one
        // set: its rays share the node tests their packets would repeat (docs/vectorization.md).
        // Smaller chunks, other scenes, AOV renders (whose counters count the one-ray walk) and
        // the shadow queue (measured: no gain) trace packets.
        if constexpr (!simd::is_scalar<Float> && !counting<Counters>) {
            if (count >= stream_chunk_min && stream_queues_) {
                const auto s = std::size_t(start);
                const StreamRays rays{q.ox.data() + s, q.oy.data() + s, q.oz.data() + s,
                                      q.dx.data() + s, q.dy.data() + s, q.dz.data() + s, nullptr, count};
                for (int i = 0; i < count; i += w) {
                    simd::store<Float>(hits.t.data() + i, Float(stream_far));
                    simd::store<Float>(hits.prim.data() + i, simd::Int<Float>(no_hit));
                }
                intersect_closest_stream<Float>(scene_, rays, hits.t.data(), hits.prim.data(), stream_work());
                return;
            }
        }
        // SIMD: the whole chunk in full packets; only the last one runs with a partial mask.
        for (int i = 0; i < count; i += w) {
            const PathRay<Float> r = load_ray<Float>(q, start + i);
            if constexpr (counting<Counters>)
                Counters::template trace<Float>(r.pixel, simd::first_lanes<Float>(count - i), depth);
            const Hit<Float> h = intersect_closest<Float, Counters>(scene_, r.ray, simd::first_lanes<Float>(count - i));
            simd::store<Float>(hits.t.data() + i, h.t);
            simd::store<Float>(hits.prim.data() + i, h.prim);
        }
    }

    /// Bin: packets whose live lanes share one material stay where they are (shaded in place);
    /// the slots of the other (mixed) packets, and only they, are sorted by key = material + 1
    /// (0 = escaped) into q_.order (render/bin.h), so each material's mixed rays are contiguous
    /// in the order shading reads them through. No ray is moved.
    RT_INLINE void bin_mixed(int count, const HitQueue& hits) {
        // SIMD: a packet of one material is shaded with its fields broadcast, not gathered
        // (MaterialLanes in render/path.h). Binning indices instead of rays: a mixed ray costs
        // its key and one int, and shading gathers its fields (one instruction each at AVX2+).
        q_.mixed.clear();
        for (int i = 0; i < count; i += w) {
            // Lanes that hit one primitive (or all escaped) share its material: no key needed.
            const simd::Int<Float> prim = simd::load<Float>(hits.prim.data() + i);
            const simd::Mask<Float> live = simd::first_lanes<Float>(count - i);
            if (all_same(prim, live)) continue;
            const simd::Int<Float> key = material_key<Float>(scene_, prim);
            if (all_same(key, live)) continue;
            simd::store<Float>(q_.key.data() + i, key);
            for (int k = i; k < std::min(i + w, count); ++k) q_.mixed.push_back(k);
        }
        bin_by_key(q_.key.data(), scene_.materials.type.size() + 1, q_.mixed, q_.offsets, q_.order.data());
        // The last packet's lanes past the mixed rays read slot 0: in range, and masked off.
        for (std::size_t k = q_.mixed.size(); k < q_.mixed.size() + std::size_t(w); ++k) q_.order[k] = 0;
    }

    /// Whether the lanes in `live` all hold the same value (none live: true).
    [[nodiscard]] RT_INLINE static bool all_same(const simd::Int<Float>& key, const simd::Mask<Float>& live) {
        const std::uint32_t bits = simd::bitmask(live);
        if (bits == 0) return true;
        const std::int32_t first = simd::lane(key, __builtin_ctz(bits));
        return simd::all(!live || simd::float_mask<Float>(key == simd::Int<Float>(first)));
    }

    /// Shade: first every packet of the chunk whose live lanes share one material, read
    /// straight from the queue with its hits, then the mixed rays in their binned order, read
    /// through q_.order.
    RT_INLINE void shade_chunk(const RayQueue& q, int start, int count, const HitQueue& hits, int depth,
                               BounceStats& stats,
                               RayQueue& next, BounceStats& child) {
        using Int = simd::Int<Float>;
        // One call site of shade_packet for both passes: GCC inlines it once, and the unit's
        // inlining budget stays for shade()'s own helpers (docs/benchmarks.md).
        const int mixed = int(q_.mixed.size());
        std::size_t m = 0;  // the next mixed slot: mixed packets are listed lane by lane, in order
        for (int pass = 0; pass < 2; ++pass) {
            const bool in_place = pass == 0;
            const int n = in_place ? count : mixed;
            for (int i = 0; i < n; i += w) {
                if (in_place && m < q_.mixed.size() && q_.mixed[m] == i) {
                    m += std::size_t(std::min(w, n - i));
                    continue;
                }
                // SIMD: in place, lanes i .. i + lanes - 1 are loaded; else the permutation's
                // slots are gathered.
                const Int slot = in_place ? Int(0) : simd::load<Float>(q_.order.data() + i);
                shade_packet(q, hits, start, slot, in_place, i, simd::first_lanes<Float>(n - i), depth, stats, next,
                             child);
            }
        }
    }

    /// Shades, lanes `live`, the chunk's rays (ray start + s of `q`, hit s) at slots s = i .. i +
    /// lanes - 1 when `contiguous` (loaded), else at the slots `slot` (gathered), with shade_rays.
    RT_INLINE void shade_packet(const RayQueue& q, const HitQueue& hits, int start, const simd::Int<Float>& slot,
                                bool contiguous, int i, const simd::Mask<Float>& live, int depth, BounceStats& stats,
                                RayQueue& next, BounceStats& child) {
        PathRay<Float> r;
        Hit<Float> h;
        if (contiguous) {
            r = load_ray<Float>(q, start + i);
            h.t = simd::load<Float>(hits.t.data() + i);
            h.prim = simd::load<Float>(hits.prim.data() + i);
        } else {
            r = gather_rays<Float>(q, slot + simd::Int<Float>(start));
            h.t = gather_lanes<Float>(hits.t.data(), slot);
            h.prim = gather_lanes<Float>(hits.prim.data(), slot);
        }
        shade_rays(r, h, live, depth, stats, next, child);
    }

    /// Shades the rays `r` (lanes `live`) whose closest hits are `h`. A shadow packet whose
    /// lanes are all lit is traced at once, as packet mode does (nothing to compact); the others
    /// go to q_.shadow (traced whenever it is full). The reflect/refract rays are compacted into
    /// `next` as they come.
    RT_INLINE void shade_rays(const PathRay<Float>& r, const Hit<Float>& h, const simd::Mask<Float>& live, int depth,
                              BounceStats& stats, RayQueue& next, BounceStats& child) {
        // SIMD: no calls (timers included) inside the packet loops: every call spills the
        // vector registers, as the ABI makes them caller-saved. So stages time whole loops.
        ShadowQueue& shadow = q_.shadow;
        const auto cast_shadow = [&](const ShadowRay<Float>& s, simd::Mask<Float> lit) {
            const int n = simd::popcount(lit);
            stats.shadow_rays += std::uint64_t(n);
            if (n == w) {
                trace_shadow_packet(s, lit);
                return;
            }
            push(shadow, s, lit);
            if (shadow.size + w > shadow.capacity) trace_shadows(shadow, stats, true);
        };
        const Spawned<Float> spawned = shade(scene_, r, h, depth, film_, cast_shadow, live);
        if (depth >= scene_.render.max_depth) return;  // shade() spawns nothing there: no mask to test
        spawn(spawned.reflect, spawned.reflect_active, depth + 1, next, child);
        spawn(spawned.refract, spawned.refract_active, depth + 1, next, child);
    }

    /// A packet of spawned rays at `depth`, lanes `keep`: traced at once when every lane is
    /// live (trace_full: nothing to compact), else compacted into `next` (their queue).
    RT_INLINE void spawn(const PathRay<Float>& r, const simd::Mask<Float>& keep, int depth, RayQueue& next,
                         BounceStats& child) {
        // Most packets spawn nothing (matte hits): their push is skipped whole.
        if (simd::none(keep)) return;
        child.lanes_uncompacted += std::uint64_t(w);
        // Where the deeper queues go through the stream traversal (intersect_chunk), full packets
        // are queued too: tracing them at once would take the stream's rays away (bunny_glass,
        // 160x90 AVX2: 195.0 M instructions with them traced at once, 162.7 M queued).
        if (!stream_queues_ && simd::all(keep) && depth <= full_trace_depth &&
            (depth >= scene_.render.max_depth || q_.at(depth + 1).size + 2 * w <= wavefront_chunk)) {
            trace_full(r, depth);
            return;
        }
        // SIMD: push's compress-stores squeeze out the dead lanes (render/queue.h). Before
        // compaction each branch with a live lane would occupy a packet of its own.
        push(next, r, keep);
    }

    /// The deepest bounce traced at once by trace_full (its calls nest once per bounce).
    static constexpr int full_trace_depth = 16;

    /// Traces a full packet of rays at `depth` straight from registers, as packet mode does
    /// (no queue, no binning: shade() takes mixed materials under masks), and shades it with
    /// shade_rays: its full children are traced the same way, the others queued. A child goes
    /// to queue depth + 1 only while that queue has room for two packets below one chunk, so
    /// every queue stays within its capacity (see flush).
    [[gnu::noinline]] void trace_full(const PathRay<Float>& r, int depth) {
        BounceStats& stats = counters_.at(depth);
        stats.rays += std::uint64_t(w);
        stats.lanes_live += std::uint64_t(w);
        stats.lanes_issued += std::uint64_t(w);
        const simd::Mask<Float> all(true);
        if constexpr (counting<Counters>) Counters::template trace<Float>(r.pixel, all, depth);
        const Hit<Float> h = intersect_closest<Float, Counters>(scene_, r.ray, all);
        shade_rays(r, h, all, depth, stats, q_.at(std::min(depth + 1, scene_.render.max_depth)),
                   counters_.at(depth + 1));
    }

    /// Trace shadows: any-hit tests for every ray queued in `sq`; unblocked ones add their
    /// contribution to the film. Empties `sq`. Timed as the `shadow` stage; then, with `resume`,
    /// the stage that was running runs on (else the next lap ends the shadow stage). Out of line:
    /// inlined into the camera loop (which GCC chose once the queues' arrays came from an arena)
    /// it cost that loop 0.2 M instructions more on small_frame at 960x540 (docs/benchmarks.md,
    /// "Wavefront memory, session 9, round 2").
    [[gnu::noinline]] void trace_shadows(ShadowQueue& sq, BounceStats& stats, bool resume) {
        if (sq.size == 0) return;
        double& running = clock_.running();
        clock_.lap(stats.seconds_shadow);
        for (int i = 0; i < sq.size; i += w)
            trace_shadow_packet(load_shadow<Float>(sq, i), simd::first_lanes<Float>(sq.size - i));
        sq.size = 0;
        if (resume) clock_.lap(running);
    }

    /// The any-hit test of the shadow rays `s` in `live`; the unblocked ones add their
    /// contribution to the film.
    RT_INLINE void trace_shadow_packet(const ShadowRay<Float>& s, const simd::Mask<Float>& live) {
        if constexpr (counting<Counters>) Counters::template shadow<Float>(s.pixel, live);
        const simd::Mask<Float> blocked = occluded<Float, Counters>(scene_, s.ray, s.t_max, live);
        deposit(film_, s.pixel, s.contribution, live && !blocked);
    }

    const SceneData& scene_;
    FilmTile& film_;
    RenderCounters& counters_;
    WavefrontQueues& q_;
    const bool stream_queues_;  ///< the queues at depth >= 1 go through the stream traversal
    const bool bin_camera_;     ///< mixed camera packets are binned (bin_camera_packets)
    StageClock clock_;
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
