// The sphere kind's data: its SoA arrays, its bounds and its leaf packing (tests: geometry/sphere.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "geometry/box.h"
#include "geometry/leaf_group.h"

namespace rt {

/// Spheres, one array per field (SoA). Index i of every array is sphere i.
struct Spheres {
    std::vector<float> cx, cy, cz, radius;
    /// radius[i] * radius[i], the float product every test forms (the list scan reads it,
    /// geometry/list_scan.h; the same bits as squaring at the test). Filled by `add`; a list whose
    /// radius2 is not as long as radius is scanned without it (KindTests<SphereKind>::staged_ready).
    std::vector<float> radius2;
    std::vector<std::uint32_t> material;  ///< index into Scene::materials
    [[nodiscard]] std::size_t size() const { return radius.size(); }
    /// Appends a sphere: every array, radius2 included.
    void add(float x, float y, float z, float r, std::uint32_t m) {
        cx.push_back(x), cy.push_back(y), cz.push_back(z), radius.push_back(r), radius2.push_back(r * r);
        material.push_back(m);
    }
};

/// The sphere kind's traits (geometry/kinds.h lists the kinds).
struct SphereKind {
    using Arrays = Spheres;
    static constexpr const char* name = "sphere";
    static constexpr const char* plural = "spheres";
    /// Rows of a leaf group: cx, cy, cz, radius.
    static constexpr int rows = 4;

    [[nodiscard]] static std::size_t size(const Spheres& s) { return s.size(); }
    /// centre -+ radius on each axis.
    [[nodiscard]] static Box3 box(const Spheres& s, std::size_t i) {
        const float c[3] = {s.cx[i], s.cy[i], s.cz[i]}, r = s.radius[i];
        Box3 b;
        for (int a = 0; a < 3; ++a) {
            b.lo[a] = c[a] - r;
            b.hi[a] = c[a] + r;
        }
        return b;
    }
    static void rows_of(const Spheres& s, std::size_t i, float* row) {
        row[0] = s.cx[i], row[1] = s.cy[i], row[2] = s.cz[i], row[3] = s.radius[i];
    }
};

using SphereGroup = LeafGroup<SphereKind>;

}  // namespace rt
