// The counted (AOV) renderers at width 1, plain x86-64, namespace rt::base (render/kernels_counted.h).
#include "render/kernels_counted.h"

namespace rt {
RT_ISA_BEGIN
void render_tile_counted(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters, AovTile& aov) {
    render_tile_counted_at<float>(scene, mode, film, counters, aov);
}
RT_ISA_END
}  // namespace rt
