// Work and memory bounds: the worst-case rays per sample of a scene, and the memory a render needs, checked before it starts.
#pragma once

#include <cstdint>
#include <string>

#include "render/kernels.h"
#include "scene/scene.h"

namespace rt {

/// The worst case of one sample's Whitted ray tree (docs/security.md, "Work and memory bounds").
/// Only dielectrics split a ray in two; when no material amplifies (every km <= 1) the weights of
/// the rays at one depth sum to at most 1 per channel, so at most 3 / min_weight of them pass the
/// min_weight cut. The bound depends on the scene alone, so it is the same for every mode.
struct WorkBound {
    double rays_per_sample = 1;  ///< closest-hit rays (primary + reflect/refract) per sample; may be +inf
    double shadow_rays_per_hit = 0;  ///< 1 per point, directional or spot light, `samples` per area light; 0 without shadows
    int depths = 1;              ///< depths 0 .. depths - 1 can hold a ray
    bool splits = false;         ///< an object is a dielectric: one ray can spawn two
    std::string amplifier;       ///< a material with a km channel > 1 (weights can grow), or empty
    /// Every ray of the tree, shadow rays included: each closest-hit ray's hit casts at most
    /// shadow_rays_per_hit of them. What render.max_rays_per_sample limits.
    [[nodiscard]] double total_rays_per_sample() const { return rays_per_sample * (1 + shadow_rays_per_hit); }
};

[[nodiscard]] WorkBound work_bound(const Scene& scene);

/// Throws rt::Error (exit 2) naming render.max_depth, render.min_weight, the lights and the bound
/// when the bound (total_rays_per_sample) exceeds scene.render.max_rays_per_sample.
void check_work_bound(const Scene& scene);

/// A lower estimate of the memory a render allocates up front, by cause (bytes).
struct MemoryNeed {
    std::uint64_t image = 0;   ///< linear float RGB of the whole image plus its 8-bit output
    std::uint64_t bvh = 0;     ///< BVH build: references, binary nodes, leaf order, wide leaves
    std::uint64_t queues = 0;  ///< wavefront queues: per thread, one per depth that can hold a ray
};

[[nodiscard]] MemoryNeed memory_need(const Scene& scene, const WorkBound& bound, Mode mode, int threads);

/// What this process may still allocate: the machine's physical memory and, when RLIMIT_AS
/// (ulimit -v) is set, what the limit leaves beyond the address space in use. `what` describes it.
struct MemoryLimit {
    std::uint64_t bytes = UINT64_MAX;
    std::string what;
};

[[nodiscard]] MemoryLimit memory_limit();

/// Throws rt::Error (exit 2) naming the largest cause when memory_need exceeds memory_limit.
void check_memory(const Scene& scene, const WorkBound& bound, Mode mode, int threads);

/// "3.8 GiB", "512.0 MiB", "12 bytes".
[[nodiscard]] std::string format_bytes(std::uint64_t bytes);

}  // namespace rt
