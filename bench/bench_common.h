// Shared helpers of raylanes_bench: ISA registration, skipping ISAs the CPU lacks.
#pragma once

#include <benchmark/benchmark.h>

#include <array>
#include <string>

#include "simd/isa.h"

namespace rt::bench {

/// Every kernel width, narrowest first (the order of the tables in docs/benchmarks.md).
inline constexpr std::array<simd::Isa, 4> all_isas{simd::Isa::scalar, simd::Isa::sse42, simd::Isa::avx2,
                                                   simd::Isa::avx512};

/// False, after marking `state` skipped with "CPU lacks <isa>", when this CPU can't run `isa`.
/// The benchmark then reports an error row and the binary still exits 0.
[[nodiscard]] inline bool isa_available(benchmark::State& state, simd::Isa isa) {
    if (simd::cpu_supports(isa)) return true;
    state.SkipWithError((std::string("CPU lacks ") + simd::isa_name(isa)).c_str());
    return false;
}

}  // namespace rt::bench
