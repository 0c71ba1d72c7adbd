// Work and memory bounds, checked before a render starts (docs/security.md, "Work and memory bounds").
#include "render/work_bound.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "bvh/bvh.h"
#include "bvh/wide.h"
#include "core/error.h"

namespace rt {
namespace {

/// Weights are float products; their rounding can raise a depth's weight sum above 1 by a few
/// units of 2^-24 per bounce, far less than this slack over max_depth <= 1000 bounces.
constexpr double weight_sum_slack = 1.01;

std::string format_count(double n) {
    if (n < 1e15) return std::to_string(std::uint64_t(n));
    char buf[64];
    std::snprintf(buf, sizeof buf, "about 2^%.0f", std::floor(std::log2(n)));
    return buf;
}

std::string format_number(double x) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", x);
    return buf;
}

std::string prefix(const Scene& scene) { return scene.path.empty() ? std::string() : scene.path + ": "; }

/// Bytes of one RayQueue slot: 12 float fields and the pixel index (render/queue.h).
constexpr std::uint64_t ray_slot_bytes = 13 * 4;
/// wavefront_chunk in render/wavefront.h: each depth's queue holds 3 chunks.
constexpr std::uint64_t chunk_rays = 512;

}  // namespace

WorkBound work_bound(const Scene& scene) {
    const RenderSettings& rs = scene.render;
    WorkBound b;
    std::vector<char> used(scene.materials.size(), 0);
    for (const std::uint32_t m : scene.spheres.material) used[m] = 1;
    for (const std::uint32_t m : scene.triangles.material) used[m] = 1;
    for (const std::uint32_t m : scene.planes.material) used[m] = 1;
    bool spawns = false;
    for (std::size_t i = 0; i < scene.materials.size(); ++i) {
        if (!used[i]) continue;
        const Material& m = scene.materials[i];
        if (m.type == MaterialType::dielectric) {
            spawns = b.splits = true;
            continue;
        }
        const float km = std::max({m.km.x, m.km.y, m.km.z});
        if (km > 0.f) spawns = true;
        if (km > 1.f && b.amplifier.empty()) b.amplifier = m.name;
    }
    // Flat shading casts no shadow rays; Blinn-Phong one per light (a sample of an area light is one).
    if (rs.shading != Shading::flat && rs.shadows)
        for (const Light& light : scene.lights) b.shadow_rays_per_hit += light.type == LightType::area ? light.samples : 1;
    // Flat shading, or nothing that reflects or refracts: the primary ray alone.
    if (rs.shading == Shading::flat || !spawns || rs.max_depth == 0) return b;

    // Rays at one depth: at most twice those of the depth before (once if nothing splits), and,
    // when no weight can grow, at most 3 / min_weight (each has a channel >= min_weight, and the
    // channels of all of them sum to at most 3).
    const double cap = b.amplifier.empty() && rs.min_weight > 0.f
                           ? std::floor(3.0 * weight_sum_slack / double(rs.min_weight))
                           : std::numeric_limits<double>::infinity();
    double at_depth = 1;
    for (int d = 1; d <= rs.max_depth; ++d) {
        at_depth = std::min(b.splits ? 2 * at_depth : at_depth, cap);
        if (at_depth < 1) break;
        b.rays_per_sample += at_depth;
        b.depths = d + 1;
    }
    return b;
}

void check_work_bound(const Scene& scene) {
    const RenderSettings& rs = scene.render;
    const WorkBound b = work_bound(scene);
    if (b.total_rays_per_sample() <= double(rs.max_rays_per_sample)) return;
    const std::string limit = ", more than the limit of " + std::to_string(rs.max_rays_per_sample) +
                              " (render.max_rays_per_sample or --max-rays-per-sample raise it)";
    if (b.rays_per_sample <= double(rs.max_rays_per_sample)) {
        // The closest-hit tree alone fits: the lights' shadow rays make it too much.
        throw Error(prefix(scene) + "the lights cast up to " + format_count(b.shadow_rays_per_hit) +
                    " shadow rays per hit (1 per light, `samples` per area light) on up to " +
                    format_count(b.rays_per_sample) + " hits per sample: " + format_count(b.total_rays_per_sample()) +
                    " rays per sample" + limit);
    }
    std::string why;
    if (!b.amplifier.empty()) {
        why = "dielectrics split a ray in two, and material '" + b.amplifier +
              "' has km > 1, so weights can grow past any render.min_weight";
    } else if (rs.min_weight > 0.f) {
        why = "dielectrics split a ray in two; up to 3 / render.min_weight = " +
              format_count(std::floor(3.0 * weight_sum_slack / double(rs.min_weight))) + " rays per depth";
    } else {
        why = "dielectrics split every ray in two and render.min_weight = 0 cuts none";
    }
    throw Error(prefix(scene) + "render.max_depth = " + std::to_string(rs.max_depth) + " with render.min_weight = " +
                format_number(rs.min_weight) + " allows up to " + format_count(b.rays_per_sample) +
                " rays per sample (" + why + ")" + limit);
}

MemoryNeed memory_need(const Scene& scene, const WorkBound& bound, Mode mode, int threads) {
    MemoryNeed need;
    const std::uint64_t pixels = std::uint64_t(scene.camera.width) * std::uint64_t(scene.camera.height);
    need.image = pixels * (3 * sizeof(float) + 3);
    const std::uint64_t spheres = scene.spheres.size(), triangles = scene.triangles.size();
    // Per primitive: a 32-byte build reference, two binary nodes, its leaf-order and material
    // ids, and at least its share of a full 8-wide leaf group (bvh/build.cpp, bvh/wide.h).
    const std::uint64_t per_primitive = 32 + 2 * sizeof(BvhNode) + 2 * sizeof(std::int32_t);
    need.bvh = (spheres + triangles) * per_primitive + triangles * (sizeof(TriangleGroup) / wide_arity) +
               spheres * (sizeof(SphereGroup) / wide_arity);
    if (mode == Mode::wavefront)
        need.queues = std::uint64_t(std::max(1, threads)) * std::uint64_t(bound.depths) * 3 * chunk_rays * ray_slot_bytes;
    return need;
}

MemoryLimit memory_limit() {
    MemoryLimit limit;
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    if (pages > 0 && page > 0) {
        limit.bytes = std::uint64_t(pages) * std::uint64_t(page);
        limit.what = "this machine's " + format_bytes(limit.bytes) + " of memory";
    }
    rlimit as{};
    if (getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) {
        // The address space in use now: the first field of /proc/self/statm, in pages (proc(5)).
        // Not an input file: the kernel's own report.
        std::uint64_t in_use = 0;
        if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
            unsigned long long size = 0;
            if (std::fscanf(f, "%llu", &size) == 1 && page > 0) in_use = size * std::uint64_t(page);
            std::fclose(f);
        }
        const std::uint64_t cap = std::uint64_t(as.rlim_cur);
        const std::uint64_t left = cap > in_use ? cap - in_use : 0;
        if (left < limit.bytes) {
            limit.bytes = left;
            limit.what = "the " + format_bytes(left) + " that the address-space limit (ulimit -v, " + format_bytes(cap) +
                         ") leaves";
        }
    }
    return limit;
}

void check_memory(const Scene& scene, const WorkBound& bound, Mode mode, int threads) {
    const MemoryNeed need = memory_need(scene, bound, mode, threads);
    const std::uint64_t total = need.image + need.bvh + need.queues;
    const MemoryLimit limit = memory_limit();
    if (total <= limit.bytes) return;
    std::string cause;
    if (need.image >= need.bvh && need.image >= need.queues) {
        cause = "camera.width x camera.height = " + std::to_string(scene.camera.width) + " x " +
                std::to_string(scene.camera.height) + " needs " + format_bytes(need.image) +
                " for the image (15 bytes per pixel)";
    } else if (need.bvh >= need.queues) {
        cause = std::to_string(scene.spheres.size() + scene.triangles.size()) + " primitives need at least " +
                format_bytes(need.bvh) + " for the BVH";
    } else {
        cause = "render.max_depth = " + std::to_string(scene.render.max_depth) + " with " + std::to_string(threads) +
                " threads needs " + format_bytes(need.queues) + " of wavefront queues";
    }
    throw Error(prefix(scene) + cause + ", " + format_bytes(total) + " in all, more than " + limit.what);
}

std::string format_bytes(std::uint64_t bytes) {
    char buf[64];
    if (bytes >= (std::uint64_t(1) << 30))
        std::snprintf(buf, sizeof buf, "%.1f GiB", double(bytes) / double(std::uint64_t(1) << 30));
    else if (bytes >= (std::uint64_t(1) << 20))
        std::snprintf(buf, sizeof buf, "%.1f MiB", double(bytes) / double(std::uint64_t(1) << 20));
    else
        std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(bytes));
    return buf;
}

}  // namespace rt
