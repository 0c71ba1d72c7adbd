// The counted (AOV) renderers for AVX2 + FMA (8 lanes), namespace rt::avx2 (render/kernels_counted.h).
#include "render/kernels_counted.h"

namespace rt {
RT_ISA_BEGIN
void render_tile_counted(const SceneData& scene, Mode mode, FilmTile& film, RenderCounters& counters, AovTile& aov) {
    render_tile_counted_at<simd::Batch<xsimd::fma3<xsimd::avx2>>>(scene, mode, film, counters, aov);
}
RT_ISA_END
}  // namespace rt
