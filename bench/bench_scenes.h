// Procedural benchmark workloads built in code: a sum-of-sines heightfield and a random field of
// balls, with camera (coherent), random (incoherent) and shadow ray sets in SoA form.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "probes/probes.h"
#include "scene/append_triangle.h"
#include "scene/scene.h"
#include "simd/aligned.h"

namespace rt::bench {

/// A procedural scene: what raylanes takes (`scene`), the same triangles as an indexed mesh (what
/// a peer such as Embree takes), the bounds of every primitive and a point light outside them.
struct BenchScene {
    std::string name;
    Scene scene;
    std::vector<float> vertices;         ///< x, y, z per mesh vertex, then 1 float of padding (16-byte loads)
    std::vector<std::uint32_t> indices;  ///< a, b, c per triangle, in the order of scene.triangles
    Float3 lo, hi;
    Float3 light;
};

/// A smooth height over [-1, 1]^2: a sum of sines, |h| <= 0.2.
[[nodiscard]] inline float terrain_height(float x, float z) {
    return 0.08f * std::sin(3.1f * x + 0.5f) + 0.05f * std::sin(5.3f * z + 1.3f) +
           0.04f * std::sin(7.9f * (x + z)) + 0.03f * std::sin(13.7f * x - 11.3f * z + 0.7f);
}

/// Shared by both procedural scenes: one phong material, the point light, a 1024x1024 camera.
inline void set_common(BenchScene& b, Float3 eye, Float3 look_at, float fov_y, Float3 light) {
    Material m;
    m.name = "grey";
    m.kd = {0.7f, 0.7f, 0.7f};
    b.scene.path = "<" + b.name + ">";
    b.scene.materials = {m};
    b.scene.camera = CameraSpec{eye, look_at, Float3{0.f, 1.f, 0.f}, fov_y, 1024, 1024};
    b.light = light;
    Light l;
    l.position = light;
    l.intensity = {1.f, 1.f, 1.f};
    b.scene.lights = {l};
}

/// A heightfield over [-1, 1]^2 in x, z: `cells` x `cells` squares of two triangles each
/// (2 cells^2 triangles), normals facing +y, seen from above at a slant.
[[nodiscard]] inline BenchScene terrain_scene(std::string name, int cells) {
    BenchScene b;
    b.name = std::move(name);
    const int n = cells + 1;  // vertices per side
    const auto at = [&](int i, int k) { return Float3{-1.f + 2.f * float(i) / float(cells), 0.f,
                                                      -1.f + 2.f * float(k) / float(cells)}; };
    b.vertices.reserve(std::size_t(n) * std::size_t(n) * 3 + 1);
    b.lo = {-1.f, 1e30f, -1.f};
    b.hi = {1.f, -1e30f, 1.f};
    for (int k = 0; k < n; ++k)
        for (int i = 0; i < n; ++i) {
            Float3 p = at(i, k);
            p.y = terrain_height(p.x, p.z);
            b.vertices.insert(b.vertices.end(), {p.x, p.y, p.z});
            b.lo.y = std::min(b.lo.y, p.y);
            b.hi.y = std::max(b.hi.y, p.y);
        }
    b.vertices.push_back(0.f);
    const auto vertex = [&](std::uint32_t v) {
        return Float3{b.vertices[3 * v], b.vertices[3 * v + 1], b.vertices[3 * v + 2]};
    };
    const auto add = [&](std::uint32_t v0, std::uint32_t v1, std::uint32_t v2) {
        if (append_triangle(b.scene.triangles, vertex(v0), vertex(v1), vertex(v2), 0) != TriangleShape::ok)
            throw std::runtime_error("degenerate terrain triangle");
        b.indices.insert(b.indices.end(), {v0, v1, v2});
    };
    for (int k = 0; k < cells; ++k)
        for (int i = 0; i < cells; ++i) {
            const auto v00 = std::uint32_t(k * n + i), v10 = v00 + 1, v01 = v00 + std::uint32_t(n), v11 = v01 + 1;
            add(v00, v01, v10);  // (b-a) x (c-a) points +y
            add(v10, v01, v11);
        }
    // About 80% of the camera rays hit; the light is low (about 18 degrees up), so ridges cast shadows.
    set_common(b, {0.f, 1.6f, 1.6f}, {0.f, -0.2f, -0.1f}, 45.f, {2.f, 0.8f, -1.5f});
    return b;
}

/// `count` balls with centres uniform in [-1, 1]^3 (seeded mt19937) and radii uniform in
/// [0.5, 1.5] r, r chosen so a ray's mean free path through the field is about 0.4.
[[nodiscard]] inline BenchScene balls_scene(std::string name, int count, std::uint32_t seed) {
    BenchScene b;
    b.name = std::move(name);
    const float r = std::sqrt(8.f / (float(count) * 0.4f * 3.14159265f));
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> pos(-1.f, 1.f), rad(0.5f * r, 1.5f * r);
    Spheres& s = b.scene.spheres;
    b.lo = {1e30f, 1e30f, 1e30f};
    b.hi = {-1e30f, -1e30f, -1e30f};
    for (int i = 0; i < count; ++i) {
        const float x = pos(rng), y = pos(rng), z = pos(rng), radius = rad(rng);
        s.add(x, y, z, radius, 0);
        b.lo = {std::min(b.lo.x, x - radius), std::min(b.lo.y, y - radius), std::min(b.lo.z, z - radius)};
        b.hi = {std::max(b.hi.x, x + radius), std::max(b.hi.y, y + radius), std::max(b.hi.z, z + radius)};
    }
    set_common(b, {0.3f, 0.4f, 3.2f}, {0.f, 0.f, 0.f}, 40.f, {2.5f, 3.f, 2.5f});
    return b;
}

/// Rays in SoA form, every array 64-byte aligned and padded to a multiple of 16 (simd::AlignedArray);
/// directions unit length; each ray's segment is (0, t_max).
struct RaySet {
    int count = 0;
    simd::AlignedArray<float> ox, oy, oz, dx, dy, dz, t_max;

    RaySet() = default;
    explicit RaySet(int n) : count(n) {
        for (auto* a : {&ox, &oy, &oz, &dx, &dy, &dz, &t_max}) a->reset(std::size_t(n));
    }
    /// Ray i: origin o, direction d normalised here, segment (0, tmax).
    void set(int i, Float3 o, Float3 d, float tmax) {
        const float len = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
        const auto k = std::size_t(i);
        ox[k] = o.x; oy[k] = o.y; oz[k] = o.z;
        dx[k] = d.x / len; dy[k] = d.y / len; dz[k] = d.z / len;
        t_max[k] = tmax;
    }
    /// Rays [first, first + n) for the kernel table; `first` must be a multiple of 16.
    [[nodiscard]] ProbeRays probe(int first, int n) const {
        const auto f = std::size_t(first);
        return {ox.data() + f, oy.data() + f, oz.data() + f, dx.data() + f, dy.data() + f, dz.data() + f, n};
    }
};

/// One ray through the centre of every pixel of `cam`, in 4x4 tiles (row-major tiles, row-major
/// pixels inside a tile) so that a packet of 16, or two of 8, covers a small square of the image.
/// `cam.width` and `cam.height` must be multiples of 4.
[[nodiscard]] inline RaySet primary_rays(const CameraFrame& cam) {
    RaySet r(cam.width * cam.height);
    int i = 0;
    for (int ty = 0; ty < cam.height; ty += 4)
        for (int tx = 0; tx < cam.width; tx += 4)
            for (int y = ty; y < ty + 4; ++y)
                for (int x = tx; x < tx + 4; ++x) {
                    const float u = ((float(x) + 0.5f) / float(cam.width) * 2.f - 1.f) * cam.half_w;
                    const float v = (1.f - (float(y) + 0.5f) / float(cam.height) * 2.f) * cam.half_h;
                    const Float3 d{cam.forward.x + u * cam.right.x + v * cam.up.x,
                                   cam.forward.y + u * cam.right.y + v * cam.up.y,
                                   cam.forward.z + u * cam.right.z + v * cam.up.z};
                    r.set(i++, cam.eye, d, std::numeric_limits<float>::infinity());
                }
    return r;
}

/// `count` rays with origins uniform in the scene's box and directions uniform on the sphere.
[[nodiscard]] inline RaySet incoherent_rays(const BenchScene& b, int count, std::uint32_t seed) {
    RaySet r(count);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> unit(0.f, 1.f);
    const auto lerp = [&](float lo, float hi) { return lo + (hi - lo) * unit(rng); };
    for (int i = 0; i < count; ++i) {
        const Float3 o{lerp(b.lo.x, b.hi.x), lerp(b.lo.y, b.hi.y), lerp(b.lo.z, b.hi.z)};
        const float z = lerp(-1.f, 1.f), phi = lerp(0.f, 6.2831853f), s = std::sqrt(std::max(0.f, 1.f - z * z));
        r.set(i, o, {s * std::cos(phi), s * std::sin(phi), z}, std::numeric_limits<float>::infinity());
    }
    return r;
}

/// The shadow rays of the hits of `primary` (t, prim as closest_hits returns them; prim < 0 is
/// a miss), in the order of the primary rays. As a Whitted renderer does, only hits whose
/// surface faces the light (n.l > 0, n turned towards the viewer) get one: from the hit point,
/// lifted by `lift` along that normal, to the light (t_max = distance to it).
[[nodiscard]] inline RaySet shadow_rays(const BenchScene& b, const RaySet& primary, const float* t,
                                        const std::int32_t* prim, float lift = 1e-4f) {
    const Spheres& s = b.scene.spheres;
    const Triangles& tri = b.scene.triangles;
    const auto n_spheres = std::int32_t(s.size());
    std::vector<Float3> org, to_light;
    for (int i = 0; i < primary.count; ++i) {
        if (prim[i] < 0) continue;
        const auto j = std::size_t(i);
        const Float3 d{primary.dx[j], primary.dy[j], primary.dz[j]};
        const Float3 p{primary.ox[j] + t[i] * d.x, primary.oy[j] + t[i] * d.y, primary.oz[j] + t[i] * d.z};
        Float3 n;
        if (prim[i] < n_spheres) {
            const auto q = std::size_t(prim[i]);
            n = {(p.x - s.cx[q]) / s.radius[q], (p.y - s.cy[q]) / s.radius[q], (p.z - s.cz[q]) / s.radius[q]};
        } else {
            const auto q = std::size_t(prim[i] - n_spheres);
            n = {tri.nx[q], tri.ny[q], tri.nz[q]};
        }
        const float side = (n.x * d.x + n.y * d.y + n.z * d.z) < 0.f ? 1.f : -1.f;
        n = {side * n.x, side * n.y, side * n.z};
        const Float3 l{b.light.x - p.x, b.light.y - p.y, b.light.z - p.z};
        if (n.x * l.x + n.y * l.y + n.z * l.z <= 0.f) continue;  // faces away: no shadow ray
        const Float3 o{p.x + lift * n.x, p.y + lift * n.y, p.z + lift * n.z};
        org.push_back(o);
        to_light.push_back({b.light.x - o.x, b.light.y - o.y, b.light.z - o.z});
    }
    RaySet r(int(org.size()));
    for (std::size_t k = 0; k < org.size(); ++k) {
        const Float3 v = to_light[k];
        r.set(int(k), org[k], v, std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z));
    }
    return r;
}

}  // namespace rt::bench
