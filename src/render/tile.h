// The Whitted tile renderer (packet mode, and at width 1 the scalar reference): every primary
// packet of the tile traced as a whole ray tree (Whitted 1980; Wald et al. 2001 for packets).
#pragma once

#include "render/camera_bounce.h"
#include "render/whitted.h"

namespace rt {
RT_ISA_BEGIN

/// Packet mode's camera sink: nothing is queued; the rays a camera packet spawns are traced at
/// once, each branch under its own mask, as a whole Whitted tree (trace_whitted).
template <class Float, class Counters = NoCounters>
class WhittedSink final : public CameraSink<Float> {
public:
    WhittedSink(const SceneData& scene, FilmTile& film, RenderCounters& counters)
        : CameraSink<Float>(false), scene_(scene), film_(film), counters_(counters) {}
    void queue(const PathRay<Float>&, const Hit<Float>&, const simd::Mask<Float>&) override {
        RT_ASSERT(false);  // bins is false: the camera loop shades every packet
    }
    void spawn(const PathRay<Float>& rays, const simd::Mask<Float>& keep) override {
        trace_whitted<Float, Counters>(scene_, rays, 1, film_, counters_, keep);
    }

private:
    const SceneData& scene_;
    FilmTile& film_;
    RenderCounters& counters_;
};

/// The packet renderer (and, at width 1, the scalar reference) over one tile: every sample of
/// every pixel block, each traced as a whole Whitted tree: the camera bounce by the loop the
/// wavefront shares (trace_camera_packets), the deeper ones by trace_whitted.
template <class Float, class Counters = NoCounters>
void render_tile_whitted(const SceneData& scene, FilmTile& film, RenderCounters& counters) {
    counters.at(scene.render.max_depth + 1);  // sized once: references into it stay valid
    WhittedSink<Float, Counters> sink(scene, film, counters);
    trace_camera_packets<Float, Counters>(scene, film, counters, sink);
}

RT_ISA_END
}  // namespace rt
