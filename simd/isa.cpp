// Run-time ISA detection with the compiler's cpuid builtins.
#include "simd/isa.h"

namespace rt::simd {

const char* isa_name(Isa isa) {
    switch (isa) {
        case Isa::scalar: return "scalar";
        case Isa::sse42: return "sse4.2";
        case Isa::avx2: return "avx2";
        case Isa::avx512: return "avx512";
    }
    return "?";
}

std::optional<Isa> parse_isa(std::string_view name) {
    for (Isa isa : built_isas())
        if (name == isa_name(isa)) return isa;
    return std::nullopt;
}

int isa_lanes(Isa isa) {
    switch (isa) {
        case Isa::scalar: return 1;
        case Isa::sse42: return 4;
        case Isa::avx2: return 8;
        case Isa::avx512: return 16;
    }
    return 1;
}

bool cpu_supports(Isa isa) {
    __builtin_cpu_init();
    switch (isa) {
        case Isa::scalar: return true;
        case Isa::sse42: return __builtin_cpu_supports("sse4.2") && __builtin_cpu_supports("popcnt");
        case Isa::avx2:
            // libgcc's detection checks XGETBV (the OS saves the YMM state) before reporting AVX2.
            return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                   __builtin_cpu_supports("bmi2") && cpu_supports(Isa::sse42);
        case Isa::avx512:
            return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512cd") &&
                   __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw") &&
                   cpu_supports(Isa::avx2);
    }
    return false;
}

Isa best_isa() {
    Isa best = Isa::scalar;
    for (Isa isa : built_isas())
        if (cpu_supports(isa)) best = isa;
    return best;
}

std::vector<Isa> built_isas() { return {Isa::scalar, Isa::sse42, Isa::avx2, Isa::avx512}; }

std::string isa_report() {
    std::string built = "built:", cpu = "this CPU:";
    for (Isa isa : built_isas()) {
        built += std::string(" ") + isa_name(isa);
        if (cpu_supports(isa)) cpu += std::string(" ") + isa_name(isa);
    }
    return built + "; " + cpu + "; auto picks " + isa_name(best_isa());
}

}  // namespace rt::simd
