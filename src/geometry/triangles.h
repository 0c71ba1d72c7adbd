// The triangle kind's data: its SoA arrays, its bounds and its leaf packing (tests: geometry/triangle.h).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "geometry/box.h"
#include "geometry/leaf_group.h"

namespace rt {

/// Triangles, one array per field (SoA): vertices a, b, c and the unit geometric normal
/// n = normalize((b-a) x (c-a)), precomputed at load time.
struct Triangles {
    std::vector<float> ax, ay, az, bx, by, bz, cx, cy, cz, nx, ny, nz;
    std::vector<std::uint32_t> material;
    [[nodiscard]] std::size_t size() const { return material.size(); }
};

/// The triangle kind's traits (geometry/kinds.h lists the kinds).
struct TriangleKind {
    using Arrays = Triangles;
    static constexpr const char* name = "triangle";
    static constexpr const char* plural = "triangles";
    /// Rows of a leaf group: ax, ay, az, bx, by, bz, cx, cy, cz (FoCG's a, b, c).
    static constexpr int rows = 9;

    [[nodiscard]] static std::size_t size(const Triangles& t) { return t.size(); }
    /// The least and greatest vertex coordinate on each axis.
    [[nodiscard]] static Box3 box(const Triangles& t, std::size_t i) {
        const float a[3] = {t.ax[i], t.ay[i], t.az[i]}, b[3] = {t.bx[i], t.by[i], t.bz[i]},
                    c[3] = {t.cx[i], t.cy[i], t.cz[i]};
        Box3 box;
        for (int k = 0; k < 3; ++k) {
            box.lo[k] = std::min(std::min(a[k], b[k]), c[k]);
            box.hi[k] = std::max(std::max(a[k], b[k]), c[k]);
        }
        return box;
    }
    static void rows_of(const Triangles& t, std::size_t i, float* row) {
        const float v[9] = {t.ax[i], t.ay[i], t.az[i], t.bx[i], t.by[i], t.bz[i], t.cx[i], t.cy[i], t.cz[i]};
        for (int r = 0; r < 9; ++r) row[r] = v[r];
    }
};

using TriangleGroup = LeafGroup<TriangleKind>;

}  // namespace rt
