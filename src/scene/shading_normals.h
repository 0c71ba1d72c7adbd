// Per-vertex shading normals of triangles (OBJ `vn`), interpolated across each triangle (Phong 1975; FoCG 2.7, 4.4.2).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/float3.h"

namespace rt {

/// Shading normals, one entry per triangle, indexed like Triangles (triangle j's normals at
/// vertices a, b, c are entry j), SoA. Empty when no triangle of the scene has them; otherwise
/// as long as Triangles, with `smooth` 0 for the triangles that have none (explicit triangles,
/// meshes without `vn` or with `"smooth": false`): those shade with the geometric normal.
struct TriangleShadingNormals {
    std::vector<float> ax, ay, az, bx, by, bz, cx, cy, cz;  ///< unit normals at a, b, c
    std::vector<std::int32_t> smooth;                        ///< 1: interpolate; 0: geometric
    [[nodiscard]] std::size_t size() const { return smooth.size(); }
    [[nodiscard]] bool empty() const { return smooth.empty(); }

    /// Appends entries until there are `n`, with the given normals and `smooth` flag.
    void resize(std::size_t n, const Float3& a = {}, const Float3& b = {}, const Float3& c = {},
                std::int32_t is_smooth = 0) {
        const auto put = [n](std::vector<float>& v, float x) { v.resize(n, x); };
        put(ax, a.x); put(ay, a.y); put(az, a.z);
        put(bx, b.x); put(by, b.y); put(bz, b.z);
        put(cx, c.x); put(cy, c.y); put(cz, c.z);
        smooth.resize(n, is_smooth);
    }
};

}  // namespace rt
