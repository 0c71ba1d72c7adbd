// Pinhole camera rays and the pixel samplers: center, jittered (n x n strata), random (FoCG 4.3, 13.4.1).
#pragma once

#include <cstdint>

#include "core/float3.h"
#include "core/ray.h"
#include "core/math.h"
#include "core/rng.h"

namespace rt {

/// The camera as an orthonormal frame (docs/scene-format.md, "Pixels and samplers"): forward = normalize(look_at - eye),
/// right = normalize(forward x up), up = right x forward; the image plane at distance 1 spans
/// [-half_w, half_w] x [-half_h, half_h] with half_h = tan(fov_y / 2).
struct CameraFrame {
    Float3 eye, forward, right, up;
    float half_w = 0, half_h = 0;
    int width = 0, height = 0;
    float aperture = 0;        ///< lens diameter; 0: a pinhole (core/lens.h)
    float focus_distance = 1;  ///< distance of the plane of focus along forward
};

/// How sample positions inside a pixel are chosen.
struct SamplerSpec {
    int kind = 0;     ///< 0 center, 1 jittered, 2 random (Sampler's values)
    int strata = 1;   ///< jittered: n for n x n strata
    std::uint32_t seed = 0;
};

RT_ISA_BEGIN

/// Largest float below 1: offsets stay in [0, 1) even when (k + r) / n rounds up.
inline constexpr float one_minus_ulp = 0.99999994f;

/// Offset (u, v) in [0,1)^2 of sample `sample` of pixel `pixel` (= y * width + x).
/// jittered: stratum (sample mod n, sample div n), one uniform point inside it.
template <class Float>
inline void sample_offset(const SamplerSpec& spec, const simd::UInt<Float>& pixel, const simd::UInt<Float>& sample,
                          Float& u, Float& v) {
    if (spec.kind == 0) {
        u = Float(0.5f);
        v = Float(0.5f);
        return;
    }
    const Float r0 = unit_float<Float>(hash4(spec.seed, pixel, sample, 0));
    const Float r1 = unit_float<Float>(hash4(spec.seed, pixel, sample, 1));
    if (spec.kind == 2) {
        u = r0;
        v = r1;
        return;
    }
    const Float n = Float(float(spec.strata));
    const Float s = simd::to_float(simd::as_int(sample));
    // SIMD: no integer division on lanes; s / n is exact enough to floor for s < 2^22.
    const Float sy = floor_small((s + Float(0.5f)) / n);
    const Float sx = s - sy * n;
    // (k + r) / n can round up to (k + 1) / n, the next stratum's edge: keep it just below.
    const auto in_stratum = [&](const Float& k, const Float& r) {
        const Float x = (k + r) / n, edge = (k + Float(1.f)) / n;
        const Float below_edge = simd::as_float(simd::as_int(edge) - simd::Int<Float>(1));
        return simd::min(simd::select(x >= edge, below_edge, x), Float(one_minus_ulp));
    };
    u = in_stratum(sx, r0);
    v = in_stratum(sy, r1);
}

/// The primary ray through image-plane point (px, py) = (i + u, j + v), pixel (0,0) top-left.
template <class Float>
[[nodiscard]] inline Ray<Float> camera_ray(const CameraFrame& cam, const Float& px, const Float& py) {
    const Float sx = (px * Float(2.f / float(cam.width)) - Float(1.f)) * Float(cam.half_w);
    const Float sy = (Float(1.f) - py * Float(2.f / float(cam.height))) * Float(cam.half_h);
    const Vec3<Float> dir = Vec3<Float>(cam.forward) + Vec3<Float>(cam.right) * sx + Vec3<Float>(cam.up) * sy;
    Ray<Float> ray;
    ray.org = Vec3<Float>(cam.eye);
    ray.dir = normalize(dir);
    ray.t_min = Float(0.f);
    return ray;
}

RT_ISA_END
}  // namespace rt
