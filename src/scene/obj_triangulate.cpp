// Splitting an OBJ polygon into triangles exactly as tinyobjloader 2.0 (rc10, without earcut) does, so meshes keep their triangles.
#include "scene/obj_triangulate.h"

#include <cmath>
#include <cstddef>
#include <limits>

namespace rt {

namespace {

/// W. R. Franklin's point-in-polygon test (https://wrf.ecse.rpi.edu/Research/Short_Notes/pnpoly.html),
/// as tinyobjloader calls it for a triangle.
bool inside_triangle(const float* x, const float* y, float tx, float ty) {
    bool c = false;
    for (int i = 0, j = 2; i < 3; j = i++) {
        if (((y[i] > ty) != (y[j] > ty)) && (tx < (x[j] - x[i]) * (ty - y[i]) / (y[j] - y[i]) + x[i])) c = !c;
    }
    return c;
}

void push(std::vector<std::uint32_t>& corners, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    corners.push_back(a);
    corners.push_back(b);
    corners.push_back(c);
}

}  // namespace

bool triangulate_polygon(std::span<const std::uint32_t> face, const std::vector<float>& v,
                         std::vector<std::uint32_t>& corners, std::uint64_t& budget) {
    const std::size_t n = face.size();
    const auto at = [&](std::uint32_t vertex, std::size_t axis) { return v[3 * std::size_t{vertex} + axis]; };
    if (n == 4) {
        const float e02x = at(face[2], 0) - at(face[0], 0), e02y = at(face[2], 1) - at(face[0], 1),
                    e02z = at(face[2], 2) - at(face[0], 2);
        const float e13x = at(face[3], 0) - at(face[1], 0), e13y = at(face[3], 1) - at(face[1], 1),
                    e13z = at(face[3], 2) - at(face[1], 2);
        const float sqr02 = e02x * e02x + e02y * e02y + e02z * e02z;
        const float sqr13 = e13x * e13x + e13y * e13y + e13z * e13z;
        if (sqr02 < sqr13) {
            push(corners, face[0], face[1], face[2]);
            push(corners, face[0], face[2], face[3]);
        } else {
            push(corners, face[0], face[1], face[3]);
            push(corners, face[1], face[2], face[3]);
        }
        return true;
    }

    // The two axes to work in: drop the axis along which the first corner with a cross
    // product above float epsilon in some component has its largest component.
    std::size_t axes[2] = {1, 2};
    for (std::size_t k = 0; k < n; ++k) {
        const std::uint32_t i0 = face[k % n], i1 = face[(k + 1) % n], i2 = face[(k + 2) % n];
        const float e0x = at(i1, 0) - at(i0, 0), e0y = at(i1, 1) - at(i0, 1), e0z = at(i1, 2) - at(i0, 2);
        const float e1x = at(i2, 0) - at(i1, 0), e1y = at(i2, 1) - at(i1, 1), e1z = at(i2, 2) - at(i1, 2);
        const float cx = std::fabs(e0y * e1z - e0z * e1y);
        const float cy = std::fabs(e0z * e1x - e0x * e1z);
        const float cz = std::fabs(e0x * e1y - e0y * e1x);
        const float epsilon = std::numeric_limits<float>::epsilon();
        if (cx > epsilon || cy > epsilon || cz > epsilon) {
            if (!(cx > cy && cx > cz)) {
                axes[0] = 0;
                if (cz > cx && cz > cy) axes[1] = 1;
            }
            break;
        }
    }

    const std::size_t first_corner = corners.size();
    std::vector<std::uint32_t> remaining(face.begin(), face.end());
    std::size_t guess = 0, iterations_left = n, previous_remaining = n;
    while (remaining.size() > 3 && iterations_left > 0) {
        const std::size_t m = remaining.size();
        if (budget < m) {
            corners.resize(first_corner);
            return false;
        }
        budget -= m;
        if (guess >= m) guess -= m;
        if (previous_remaining != m) {  // a vertex was clipped: start counting again
            previous_remaining = m;
            iterations_left = m;
        } else {
            --iterations_left;
        }
        std::uint32_t ind[3];
        float vx[3], vy[3];
        for (std::size_t k = 0; k < 3; ++k) {
            ind[k] = remaining[(guess + k) % m];
            vx[k] = at(ind[k], axes[0]);
            vy[k] = at(ind[k], axes[1]);
        }
        const float e0x = vx[1] - vx[0], e0y = vy[1] - vy[0], e1x = vx[2] - vx[1], e1y = vy[2] - vy[1];
        const float cross = e0x * e1y - e0y * e1x;
        // tinyobjloader's sign test: not the triangle's area, kept as it is for the same triangles.
        const float area = (vx[0] * vy[1] - vy[0] * vx[1]) * 0.5f;
        if (cross * area < 0.f) {
            ++guess;
            continue;
        }
        bool overlap = false;
        for (std::size_t other = 3; other < m && !overlap; ++other) {
            const std::uint32_t o = remaining[(guess + other) % m];
            overlap = inside_triangle(vx, vy, at(o, axes[0]), at(o, axes[1]));
        }
        if (overlap) {
            ++guess;
            continue;
        }
        push(corners, ind[0], ind[1], ind[2]);
        remaining.erase(remaining.begin() + static_cast<std::ptrdiff_t>((guess + 1) % m));
    }
    if (remaining.size() == 3) push(corners, remaining[0], remaining[1], remaining[2]);
    return true;
}

}  // namespace rt
