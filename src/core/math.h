// exp, log and pow written once over the lane type (Cephes single-precision expf/logf, S. Moshier),
// so every width rounds alike: libm's expf and xsimd's exp differ in the last bit.
#pragma once

#include "simd/lanes.h"

namespace rt {
RT_ISA_BEGIN

/// Largest integer <= x, for |x| < 2^31.
template <class Float>
[[nodiscard]] inline Float floor_small(const Float& x) {
    const Float t = simd::to_float(simd::to_int(x));  // truncates toward zero
    return simd::select(t > x, t - Float(1.f), t);
}

/// e^x, relative error about 1 ulp over the float range; 0 below -87.3 (and for -inf),
/// +inf above ln(FLT_MAX) = 88.7228, NaN for NaN.
template <class Float>
[[nodiscard]] RT_INLINE Float exp(const Float& x_in) {
    const Float x = simd::min(simd::max(x_in, Float(-87.3f)), Float(88.72283f));
    const Float n = floor_small(x * Float(1.44269504088896341f) + Float(0.5f));
    // Cody-Waite: subtract n ln 2 in two pieces so r keeps its low bits.
    const Float r = (x - n * Float(0.693359375f)) - n * Float(-2.12194440e-4f);
    Float p = Float(1.9875691500e-4f);
    p = p * r + Float(1.3981999507e-3f);
    p = p * r + Float(8.3334519073e-3f);
    p = p * r + Float(4.1665795894e-2f);
    p = p * r + Float(1.6666665459e-1f);
    p = p * r + Float(5.0000001201e-1f);
    p = (p * (r * r) + r) + Float(1.f);
    // SIMD: 2^n built from its bits, (k + 127) << 23, instead of a call to ldexp; in two halves
    // so that n = 128 (x near the overflow threshold) and n = -126 stay normal floats.
    const Float n1 = floor_small(n * Float(0.5f));
    const Float n2 = n - n1;
    const auto pow2 = [](const Float& k) { return simd::as_float((simd::to_int(k) + simd::Int<Float>(127)) << 23); };
    Float y = (p * pow2(n1)) * pow2(n2);
    y = simd::select(x_in < Float(-87.3f), Float(0.f), y);
    y = simd::select(x_in > Float(88.72283f), Float(__builtin_inff()), y);
    return simd::select(x_in != x_in, x_in, y);
}

/// Natural logarithm for normal x > 0 (callers guarantee it; pow below filters the rest).
template <class Float>
[[nodiscard]] RT_INLINE Float log_positive(const Float& x_in) {
    using Int = simd::Int<Float>;
    const Int bits = simd::as_int(x_in);
    // x = m 2^e with m in [0.5, 1).
    Float e = simd::to_float(((bits >> 23) & Int(0xff)) - Int(126));
    Float m = simd::as_float((bits & Int(0x007fffff)) | Int(0x3f000000));
    const simd::Mask<Float> small = m < Float(0.707106781186547524f);
    e = simd::select(small, e - Float(1.f), e);
    m = simd::select(small, (m + m) - Float(1.f), m - Float(1.f));
    const Float z = m * m;
    Float y = Float(7.0376836292e-2f);
    y = y * m - Float(1.1514610310e-1f);
    y = y * m + Float(1.1676998740e-1f);
    y = y * m - Float(1.2420140846e-1f);
    y = y * m + Float(1.4249322787e-1f);
    y = y * m - Float(1.6668057665e-1f);
    y = y * m + Float(2.0000714765e-1f);
    y = y * m - Float(2.4999993993e-1f);
    y = y * m + Float(3.3333331174e-1f);
    y = (y * m) * z;
    y = y + e * Float(-2.12194440e-4f);
    y = y - Float(0.5f) * z;
    return (m + y) + e * Float(0.693359375f);
}

/// x^p for x >= 0 and p > 0 (the Blinn-Phong exponent): exp(p log x). x below 2^-100 gives 0
/// (well under anything a colour can show), which also keeps denormals out of log_positive.
template <class Float>
[[nodiscard]] RT_INLINE Float pow(const Float& x, const Float& p) {
    const simd::Mask<Float> tiny = x < Float(7.8886091e-31f);
    const Float safe = simd::select(tiny, Float(1.f), x);
    // Qualified: unqualified exp(batch) would find xsimd::exp by argument-dependent lookup,
    // whose last bit differs from ours (and from the width-1 result).
    return simd::select(tiny, Float(0.f), rt::exp(p * log_positive(safe)));
}

RT_ISA_END
}  // namespace rt
