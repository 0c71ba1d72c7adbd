// Instruction sets raylanes is built for, and run-time CPU detection (not xsimd 8.1's, which
// reads AVX from the wrong cpuid leaf).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rt::simd {

/// Kernel builds, narrowest first. `scalar` is width 1 in plain x86-64.
enum class Isa { scalar, sse42, avx2, avx512 };

/// "scalar", "sse4.2", "avx2", "avx512" (the --isa spellings).
[[nodiscard]] const char* isa_name(Isa isa);
/// Parses an --isa spelling; nullopt if unknown.
[[nodiscard]] std::optional<Isa> parse_isa(std::string_view name);
/// Lanes of one float register: 1, 4, 8, 16.
[[nodiscard]] int isa_lanes(Isa isa);
/// True if this CPU (and OS, for AVX state) can run kernels built for `isa`:
/// sse4.2 needs SSE4.2+POPCNT; avx2 needs AVX2+FMA+BMI2; avx512 needs AVX-512 F, CD, DQ and BW.
[[nodiscard]] bool cpu_supports(Isa isa);
/// The widest ISA this CPU supports.
[[nodiscard]] Isa best_isa();
/// Every ISA compiled into this binary.
[[nodiscard]] std::vector<Isa> built_isas();
/// "built: scalar sse4.2 avx2 avx512; this CPU: scalar sse4.2 avx2".
[[nodiscard]] std::string isa_report();

}  // namespace rt::simd
