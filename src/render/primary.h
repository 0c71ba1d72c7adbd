// Primary rays of a tile: pixel blocks for packets, camera rays with their sample offsets (FoCG 4.3,
// 13.4.1: core/camera.h); where both the Whitted tile loop (tile.h) and the wavefront start.
#pragma once

#include <algorithm>
#include <atomic>

#include "core/camera.h"
#include "core/lens.h"
#include "render/film.h"
#include "render/path.h"

namespace rt {
RT_ISA_BEGIN

/// Pixel block of one packet: 1x1, 2x2, 4x2 or 4x4 lanes.
// SIMD: neighbouring pixels in one packet take nearly the same path through the tree
// (coherence), so the packet's node tests and leaf tests serve all of its lanes.
template <class Float>
inline constexpr int block_width = simd::lanes<Float> >= 8 ? 4 : (simd::lanes<Float> == 4 ? 2 : 1);
template <class Float>
inline constexpr int block_height = simd::lanes<Float> / block_width<Float>;

/// The primary rays of sample `sample` for pixels (x, y) of the image (`local` = index in the
/// tile film), with weight 1 in vacuum.
template <class Float>
[[nodiscard]] inline PathRay<Float> primary_rays(const SceneData& scene, const simd::Int<Float>& x,
                                                 const simd::Int<Float>& y, const simd::Int<Float>& local,
                                                 const simd::UInt<Float>& sample) {
    const CameraFrame& cam = scene.camera;
    const simd::UInt<Float> pixel = simd::as_uint(y * simd::Int<Float>(cam.width) + x);
    Float u, v;
    sample_offset<Float>(scene.sampler, pixel, sample, u, v);
    PathRay<Float> r;
    r.ray = camera_ray(cam, simd::to_float(x) + u, simd::to_float(y) + v);
    if (cam.aperture > 0.f) r.ray = lens_ray(cam, r.ray, pixel, sample, scene.sampler.seed);
    r.weight = Vec3<Float>(Float(1.f), Float(1.f), Float(1.f));
    r.medium = Vec3<Float>(Float(0.f), Float(0.f), Float(0.f));
    r.pixel = local;
    return r;
}

/// Lane k of a block at (bx, by) in the tile: its tile-local x, y and whether it is inside.
template <class Float>
inline void block_lanes(const FilmTile& film, int bx, int by, simd::Int<Float>& x, simd::Int<Float>& y,
                        simd::Mask<Float>& inside) {
    constexpr int w = simd::lanes<Float>;
    alignas(64) std::int32_t lx[w], ly[w];
    alignas(64) float in[w];
    for (int k = 0; k < w; ++k) {
        const int px = bx + k % block_width<Float>, py = by + k / block_width<Float>;
        const bool ok = px < film.width && py < film.height;
        lx[k] = ok ? px : 0;
        ly[k] = ok ? py : 0;
        in[k] = ok ? 1.f : 0.f;
    }
    x = simd::load<Float>(lx);
    y = simd::load<Float>(ly);
    inside = simd::load<Float>(in) > Float(0.f);
}

/// Calls emit(rays, inside) for the primary rays of every sample of every pixel block of the
/// tile (`inside`: the lanes within the tile), sample by sample; each row of blocks done is
/// counted in `film.progress` (pixel-samples).
template <class Float, class Emit>
inline void for_each_primary_packet(const SceneData& scene, const FilmTile& film, Emit&& emit) {
    using Int = simd::Int<Float>;
    for (int s = 0; s < scene.render.samples; ++s) {
        for (int by = 0; by < film.height; by += block_height<Float>) {
            for (int bx = 0; bx < film.width; bx += block_width<Float>) {
                Int x, y;
                simd::Mask<Float> inside;
                block_lanes<Float>(film, bx, by, x, y, inside);
                emit(primary_rays<Float>(scene, x + Int(film.x0), y + Int(film.y0), y * Int(film.width) + x,
                                         simd::UInt<Float>(std::uint32_t(s))),
                     inside);
            }
            if (film.progress != nullptr)
                film.progress->fetch_add(std::uint64_t(std::min(block_height<Float>, film.height - by)) *
                                             std::uint64_t(film.width),
                                         std::memory_order_relaxed);
        }
    }
}

RT_ISA_END
}  // namespace rt
