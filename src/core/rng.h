// Counter-based sample hash: a pure function of (seed, pixel, sample, dimension), so a render
// never depends on thread count or schedule (Salmon et al. 2011, "Parallel random numbers: as easy as 1, 2, 3").
#pragma once

#include <cstdint>

#include "simd/lanes.h"

namespace rt {
RT_ISA_BEGIN

/// One round of the "lowbias32" integer mixer (C. Wellons, hash-prospector), per lane.
template <class UInt>
[[nodiscard]] inline UInt mix32(UInt x) {
    x = x ^ (x >> 16);
    x = x * UInt(0x7feb352du);
    x = x ^ (x >> 15);
    x = x * UInt(0x846ca68bu);
    x = x ^ (x >> 16);
    return x;
}

/// 32 well-mixed bits for (seed, pixel, sample, dimension); each input goes through its own
/// round so that neighbouring counters give unrelated outputs.
template <class UInt>
[[nodiscard]] inline UInt hash4(std::uint32_t seed, const UInt& pixel, const UInt& sample, std::uint32_t dimension) {
    UInt h = mix32(UInt(seed ^ 0x9e3779b9u));
    h = mix32(h ^ pixel);
    h = mix32(h ^ (sample * UInt(0x632be5abu) + UInt(0x85ebca6bu)));
    return mix32(h ^ UInt(dimension * 0x68e31da4u + 0x1b873593u));
}

/// A float in [0, 1) from the top 24 bits of `bits` (exact: k / 2^24).
template <class Float>
[[nodiscard]] inline Float unit_float(const simd::UInt<Float>& bits) {
    return simd::to_float(simd::as_int(bits >> 8)) * Float(5.9604644775390625e-8f);
}

RT_ISA_END
}  // namespace rt
