// Decimal to double without a library call when it is exact: Clinger's fast path (W. D. Clinger, "How to read floating point numbers accurately", PLDI 1990).
#pragma once

#include <cstdint>

namespace rt {

/// mantissa * 10^exponent correctly rounded to double, when that takes one rounding: a mantissa
/// of at most 15 digits (exact in a double) and |exponent| <= 22 (10^|exponent| exact), so one
/// IEEE multiplication or division gives the correctly rounded result, the value from_chars or
/// strtod would give. False otherwise: the caller then uses std::from_chars.
[[nodiscard]] inline bool exact_decimal(std::uint64_t mantissa, int digits, int exponent, bool negative, double& value) {
    constexpr double powers[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    if (digits > 15 || exponent < -22 || exponent > 22) return false;
    const auto m = static_cast<double>(mantissa);
    value = exponent < 0 ? m / powers[-exponent] : m * powers[exponent];
    if (negative) value = -value;
    return true;
}

}  // namespace rt
