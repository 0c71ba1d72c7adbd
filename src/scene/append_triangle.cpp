// Appending a triangle to the SoA Triangles with its unit geometric normal n = normalize((b-a) x (c-a)) (FoCG 4.4.2).
#include "scene/append_triangle.h"

#include <cmath>

namespace rt {

TriangleShape triangle_normal(const Float3& a, const Float3& b, const Float3& c, Float3& n) {
    const Float3 e1{b.x - a.x, b.y - a.y, b.z - a.z};
    const Float3 e2{c.x - a.x, c.y - a.y, c.z - a.z};
    const Float3 cross{e1.y * e2.z - e1.z * e2.y, e1.z * e2.x - e1.x * e2.z, e1.x * e2.y - e1.y * e2.x};
    const float length = std::sqrt(cross.x * cross.x + cross.y * cross.y + cross.z * cross.z);
    if (length == 0.f) return TriangleShape::zero_area;
    // Three divisions, not a multiplication by 1/length: the normal every width computes.
    const Float3 unit{cross.x / length, cross.y / length, cross.z / length};
    if (!std::isfinite(length) || !std::isfinite(unit.x) || !std::isfinite(unit.y) || !std::isfinite(unit.z))
        return TriangleShape::not_finite;
    n = unit;
    return TriangleShape::ok;
}

TriangleShape append_triangle(Triangles& triangles, const Float3& a, const Float3& b, const Float3& c,
                              std::uint32_t material) {
    Float3 n;
    const TriangleShape shape = triangle_normal(a, b, c, n);
    if (shape != TriangleShape::ok) return shape;
    triangles.ax.push_back(a.x);
    triangles.ay.push_back(a.y);
    triangles.az.push_back(a.z);
    triangles.bx.push_back(b.x);
    triangles.by.push_back(b.y);
    triangles.bz.push_back(b.z);
    triangles.cx.push_back(c.x);
    triangles.cy.push_back(c.y);
    triangles.cz.push_back(c.z);
    triangles.nx.push_back(n.x);
    triangles.ny.push_back(n.y);
    triangles.nz.push_back(n.z);
    triangles.material.push_back(material);
    return shape;
}

}  // namespace rt
