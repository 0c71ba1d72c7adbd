// The plane kind's data: its SoA arrays and its traits, an unbounded kind kept outside the BVH (tests: geometry/plane.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rt {

/// Infinite planes, one array per field (SoA): a point p0 on the plane and its unit normal n
/// (normalised at load time). Index i of every array is plane i.
struct Planes {
    std::vector<float> px, py, pz, nx, ny, nz;
    std::vector<std::uint32_t> material;  ///< index into Scene::materials
    [[nodiscard]] std::size_t size() const { return material.size(); }
};

/// The plane kind's traits (geometry/kinds.h lists it among UnboundedKinds). A plane has no
/// box, so it is in no BVH leaf: the queries test every plane beside the traversal
/// (render/intersect.h), and plane ids follow the ids of every bounded kind (geometry/prim_id.h).
struct PlaneKind {
    using Arrays = Planes;
    static constexpr const char* name = "plane";
    static constexpr const char* plural = "planes";
    /// Rows of a group of planes: px, py, pz, nx, ny, nz.
    static constexpr int rows = 6;

    [[nodiscard]] static std::size_t size(const Planes& p) { return p.size(); }
    static void rows_of(const Planes& p, std::size_t i, float* row) {
        row[0] = p.px[i], row[1] = p.py[i], row[2] = p.pz[i], row[3] = p.nx[i], row[4] = p.ny[i], row[5] = p.nz[i];
    }
};

}  // namespace rt
