// Vec3<Float>: a 3-vector of lanes (one point or direction per ray); FoCG ch. 2.4.
#pragma once

#include "core/float3.h"
#include "simd/lanes.h"

namespace rt {
RT_ISA_BEGIN

/// x, y, z each hold one value per lane. `Float` is `float` or `simd::Batch<Arch>`.
template <class Float>
struct Vec3 {
    Float x, y, z;

    Vec3() = default;
    Vec3(Float x_, Float y_, Float z_) : x(x_), y(y_), z(z_) {}
    /// SIMD: broadcasts one stored point to every lane ("primitives are broadcast").
    explicit Vec3(const Float3& v) : x(v.x), y(v.y), z(v.z) {}
};

template <class Float> [[nodiscard]] inline Vec3<Float> operator+(const Vec3<Float>& a, const Vec3<Float>& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class Float> [[nodiscard]] inline Vec3<Float> operator-(const Vec3<Float>& a, const Vec3<Float>& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class Float> [[nodiscard]] inline Vec3<Float> operator-(const Vec3<Float>& a) { return {-a.x, -a.y, -a.z}; }
/// Component-wise product (colours: coefficient times intensity).
template <class Float> [[nodiscard]] inline Vec3<Float> operator*(const Vec3<Float>& a, const Vec3<Float>& b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
template <class Float> [[nodiscard]] inline Vec3<Float> operator*(const Vec3<Float>& a, const Float& s) { return {a.x * s, a.y * s, a.z * s}; }
template <class Float> [[nodiscard]] inline Vec3<Float> operator*(const Float& s, const Vec3<Float>& a) { return {s * a.x, s * a.y, s * a.z}; }
template <class Float> [[nodiscard]] inline Vec3<Float> operator/(const Vec3<Float>& a, const Float& s) { return {a.x / s, a.y / s, a.z / s}; }

/// Dot product, summed left to right so every width rounds alike.
template <class Float> [[nodiscard]] inline Float dot(const Vec3<Float>& a, const Vec3<Float>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class Float> [[nodiscard]] inline Vec3<Float> cross(const Vec3<Float>& a, const Vec3<Float>& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class Float> [[nodiscard]] inline Float length(const Vec3<Float>& a) { return simd::sqrt(dot(a, a)); }
/// a / |a|, three divisions (not a multiply by 1/|a|, which rounds differently).
template <class Float> [[nodiscard]] inline Vec3<Float> normalize(const Vec3<Float>& a) { return a / length(a); }
/// Lane-wise select of whole vectors.
template <class Float> [[nodiscard]] inline Vec3<Float> select(const simd::Mask<Float>& m, const Vec3<Float>& a, const Vec3<Float>& b) {
    return {simd::select(m, a.x, b.x), simd::select(m, a.y, b.y), simd::select(m, a.z, b.z)};
}
/// Largest of the three components (a ray's weight is the largest channel of its throughput).
template <class Float> [[nodiscard]] inline Float max_component(const Vec3<Float>& a) { return simd::max(simd::max(a.x, a.y), a.z); }

RT_ISA_END
}  // namespace rt
