// Axis-aligned boxes: the bounds every primitive kind reports and the BVH is built from.
#pragma once

#include <algorithm>
#include <limits>

namespace rt {

/// The box [lo, hi] on each axis. A default box is empty (lo = +inf, hi = -inf): growing it by
/// a box gives that box.
struct Box3 {
    static constexpr float inf = std::numeric_limits<float>::infinity();
    float lo[3] = {inf, inf, inf};
    float hi[3] = {-inf, -inf, -inf};

    /// The union with `b`. `std::min(lo, x)` is `x < lo ? x : lo`, as the build's SIMD rows
    /// grow their boxes (bvh/build.cpp), so both give the same bits.
    void grow(const Box3& b) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], b.lo[a]);
            hi[a] = std::max(hi[a], b.hi[a]);
        }
    }
    /// True for the default box (and any box whose x range is inverted or NaN).
    [[nodiscard]] bool empty() const { return !(hi[0] >= lo[0]); }
};

/// Half the surface area of a box with extents x, y, z: xy + yz + zx, summed left to right in
/// T (float where the build compares splits, double for statistics).
template <class T>
[[nodiscard]] constexpr T half_area(T x, T y, T z) {
    return x * y + y * z + z * x;
}

/// Surface area of the box [lo, hi] in double; 0 for an empty box (see Box3::empty).
[[nodiscard]] inline double box_area(const float* lo, const float* hi) {
    if (!(hi[0] >= lo[0])) return 0;
    return 2 * half_area(double(hi[0]) - lo[0], double(hi[1]) - lo[1], double(hi[2]) - lo[2]);
}

}  // namespace rt
