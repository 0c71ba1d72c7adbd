// Shared helpers of raylanes_bench: ISA registration, skipping ISAs the CPU lacks.
#pragma once

#include <benchmark/benchmark.h>

#include <array>
#include <cstdlib>
#include <optional>
#include <string>

#include "simd/isa.h"

namespace rt::bench {

/// Every kernel width, narrowest first (the order of the tables in docs/benchmarks.md).
inline constexpr std::array<simd::Isa, 4> all_isas{simd::Isa::scalar, simd::Isa::sse42, simd::Isa::avx2,
                                                   simd::Isa::avx512};

/// RT_BENCH_MAX_ISA=sse4.2|avx2|... in the environment: ISAs above it are skipped as if the CPU
/// lacked them (to check the skip path, or to compare against a narrower machine's run).
[[nodiscard]] inline std::optional<simd::Isa> max_isa() {
    const char* env = std::getenv("RT_BENCH_MAX_ISA");
    return env != nullptr ? simd::parse_isa(env) : std::nullopt;
}

/// False, after marking `state` skipped with "CPU lacks <isa>", when this CPU can't run `isa`.
/// The benchmark then reports an error row and the binary still exits 0.
[[nodiscard]] inline bool isa_available(benchmark::State& state, simd::Isa isa) {
    static const std::optional<simd::Isa> cap = max_isa();
    if (simd::cpu_supports(isa) && (!cap || isa <= *cap)) return true;
    const std::string why = simd::cpu_supports(isa)
                                ? std::string(simd::isa_name(isa)) + " skipped: RT_BENCH_MAX_ISA=" + simd::isa_name(*cap)
                                : std::string("CPU lacks ") + simd::isa_name(isa);
    state.SkipWithError(why.c_str());
    return false;
}

}  // namespace rt::bench
