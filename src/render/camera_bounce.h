// The camera rays' bounce, one body for packet mode and the wavefront: each camera packet of a
// tile is traced and, where it is coherent, shaded here; only what diverges leaves this loop, to
// packet mode's recursion or the wavefront's queues (Afra et al. 2016, hybrid packet/wavefront
// traversal; docs/design-notes.md, "The three renderers").
#pragma once

#include "render/bin.h"
#include "render/primary.h"
#include "render/whitted.h"

namespace rt {
RT_ISA_BEGIN

/// Where the camera loop (trace_camera_packets) sends what a coherent packet does not finish
/// there. Packet mode traces the spawned rays at once, recursively (render/tile.h); the wavefront
/// queues incoherent camera packets for binning and spawned rays by depth (render/wavefront.h).
/// Virtual: the loop is one instantiation for both modes; a call is made only for a packet
/// that is queued or spawns.
template <class Float>
class CameraSink {
public:
    /// `bins`: incoherent camera packets (partial, or of more than one material) go to queue()
    /// unshaded; false: every packet is shaded in the loop.
    explicit CameraSink(bool bins) : bins(bins) {}
    CameraSink(const CameraSink&) = delete;
    CameraSink& operator=(const CameraSink&) = delete;

    /// Takes the camera rays `rays` (lanes `inside`), whose closest hits are `hit`, unshaded.
    virtual void queue(const PathRay<Float>& rays, const Hit<Float>& hit, const simd::Mask<Float>& inside) = 0;
    /// Takes the depth-1 rays `rays` a shaded camera packet spawned (lanes `keep`, at least one).
    virtual void spawn(const PathRay<Float>& rays, const simd::Mask<Float>& keep) = 0;

    const bool bins;

protected:
    ~CameraSink() = default;
};

/// Traces every camera packet of the tile (for_each_primary_packet) to its closest hits, counted
/// in depth 0's stats. A coherent packet (every packet, unless `sink.bins`; else a full packet of
/// one material: binning would leave it as it is) is shaded here with packet mode's shadow rays
/// (ShadowsAtOnce), and its reflected and refracted rays go to `sink.spawn`; the others go to
/// `sink.queue`, unshaded. `counters` must be sized past max_depth (references stay valid).
template <class Float, class Counters = NoCounters>
void trace_camera_packets(const SceneData& scene, FilmTile& film, RenderCounters& counters, CameraSink<Float>& sink) {
    constexpr int w = simd::lanes<Float>;
    BounceStats& bounce = counters.at(0);
    const bool bins = sink.bins;
    // SIMD: the packet body inlined into the camera loop: as a call, the rays would be spilled
    // to memory and read back for every packet.
    const auto packet = [&](const PathRay<Float>& rays, const simd::Mask<Float>& inside) RT_INLINE_LAMBDA {
        const int live = simd::popcount(inside);
        bounce.rays += std::uint64_t(live);
        bounce.lanes_live += std::uint64_t(live);
        bounce.lanes_issued += std::uint64_t(w);
        if constexpr (counting<Counters>) Counters::template trace<Float>(rays.pixel, inside, 0);
        const Hit<Float> hit = intersect_closest<Float, Counters>(scene, rays.ray, inside);
        if (bins && !(live == w && one_material_full<Float>(scene, hit.prim))) {
            sink.queue(rays, hit, inside);
            return;
        }
        const Spawned<Float> next =
            shade(scene, rays, hit, 0, film, ShadowsAtOnce<Float, Counters>{scene, film, bounce}, inside);
        // SIMD: each branch leaves with its own mask: packet mode traces it under that mask,
        // the wavefront compacts its live lanes into the depth-1 queue.
        if (simd::any(next.reflect_active)) sink.spawn(next.reflect, next.reflect_active);
        if (simd::any(next.refract_active)) sink.spawn(next.refract, next.refract_active);
    };
    for_each_primary_packet<Float>(scene, film, packet);
}

RT_ISA_END
}  // namespace rt
