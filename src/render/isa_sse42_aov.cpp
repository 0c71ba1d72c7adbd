// The counted (AOV) renderers for SSE4.2 (4 lanes), namespace rt::sse42 (render/kernels_counted.h).
#include "render/kernels_counted.h"

namespace rt {
RT_ISA_BEGIN
void render_tile_counted(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters, AovTile& aov) {
    render_tile_counted_at<simd::Batch<xsimd::sse4_2>>(scene, mode, film, counters, aov);
}
RT_ISA_END
}  // namespace rt
