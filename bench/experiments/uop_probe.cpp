// Throughput and latency of the instructions the intersection kernels lean on (AVX-512 CPU
// needed): independent streams give the reciprocal throughput, a dependent chain the latency,
// both in cycles at the clock given on the command line (a VM hides the real one; on the
// machine of docs/benchmarks.md a dependent vaddps chain suggests about 3.1-3.3 GHz). Built with
// the AVX-512 kernels' flags when CMake is configured with -DRAYLANES_EXPERIMENTS=ON:
//
//   cmake --preset release -DRAYLANES_EXPERIMENTS=ON
//   cmake --build --preset release --target rt_experiment_uop_probe_avx512
//   build/release/experiments/uop_probe_avx512 3.1
#include <chrono>
#include <cstdio>
#include <cstdlib>

static double ghz = 3.1;

// Runs `body` (`per` instructions of interest) 20M times with zmm0..zmm8 = 1.0 (or -1.0) and
// k1 = k2 = all ones; prints cycles per instruction, best of 7.
#define PROBE(name, per, init, body)                                                                        \
    {                                                                                                       \
        double best = 1e30;                                                                                 \
        for (int rep = 0; rep < 7; ++rep) {                                                                 \
            long n = 20000000;                                                                              \
            const auto t0 = std::chrono::steady_clock::now();                                               \
            asm volatile("mov $" init ", %%eax\n vpbroadcastd %%eax, %%zmm8\n vmovaps %%zmm8, %%zmm0\n"     \
                         "vmovaps %%zmm8, %%zmm1\n kxnorw %%k0, %%k0, %%k1\n kxnorw %%k0, %%k0, %%k2\n"     \
                         "1:\n" body "dec %0\n jnz 1b\n"                                                    \
                         : "+r"(n)                                                                          \
                         :                                                                                  \
                         : "xmm0", "xmm1", "xmm2", "xmm3", "xmm4", "xmm5", "xmm6", "xmm7", "xmm8", "eax",   \
                           "k1", "k2", "k3", "k4", "k5", "k6", "cc");                                       \
            const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); \
            if (s < best) best = s;                                                                         \
        }                                                                                                   \
        std::printf("%-46s %6.2f cycles\n", name, best * ghz * 1e9 / (per * 20e6));                          \
    }

#define ONE "0x3f800000"
#define MINUS_ONE "0xbf800000"
#define X8(i) i i i i i i i i
#define IND8(op, r) op " %%" r "8, %%" r "2\n" op " %%" r "8, %%" r "3\n" op " %%" r "8, %%" r "4\n" op \
    " %%" r "8, %%" r "5\n" op " %%" r "8, %%" r "6\n" op " %%" r "8, %%" r "7\n" op " %%" r "8, %%" r   \
    "2\n" op " %%" r "8, %%" r "3\n"
#define ACC8(op) op " %%zmm8, %%zmm0, %%zmm0\n" op " %%zmm8, %%zmm1, %%zmm1\n" op " %%zmm8, %%zmm2, %%zmm2\n" \
    op " %%zmm8, %%zmm3, %%zmm3\n" op " %%zmm8, %%zmm4, %%zmm4\n" op " %%zmm8, %%zmm5, %%zmm5\n" op         \
    " %%zmm8, %%zmm6, %%zmm6\n" op " %%zmm8, %%zmm7, %%zmm7\n"
#define CMPK8 "vcmpltps %%zmm8, %%zmm0, %%k1\n vcmpltps %%zmm8, %%zmm1, %%k2\n vcmpltps %%zmm8, %%zmm0, %%k3\n" \
    "vcmpltps %%zmm8, %%zmm1, %%k4\n vcmpltps %%zmm8, %%zmm0, %%k5\n vcmpltps %%zmm8, %%zmm1, %%k6\n"          \
    "vcmpltps %%zmm8, %%zmm0, %%k1\n vcmpltps %%zmm8, %%zmm1, %%k2\n"
#define KAND8 "kandw %%k1, %%k2, %%k3\n kandw %%k1, %%k2, %%k4\n kandw %%k1, %%k2, %%k5\n kandw %%k1, %%k2, %%k6\n" \
    "kandw %%k1, %%k2, %%k3\n kandw %%k1, %%k2, %%k4\n kandw %%k1, %%k2, %%k5\n kandw %%k1, %%k2, %%k6\n"
#define CMPY8 "vcmpltps %%ymm8, %%ymm0, %%ymm2\n vcmpltps %%ymm8, %%ymm1, %%ymm3\n vcmpltps %%ymm8, %%ymm0, %%ymm4\n" \
    "vcmpltps %%ymm8, %%ymm1, %%ymm5\n vcmpltps %%ymm8, %%ymm0, %%ymm6\n vcmpltps %%ymm8, %%ymm1, %%ymm7\n"         \
    "vcmpltps %%ymm8, %%ymm0, %%ymm2\n vcmpltps %%ymm8, %%ymm1, %%ymm3\n"

int main(int argc, char** argv) {
    if (argc > 1) ghz = std::atof(argv[1]);
    std::printf("reciprocal throughput (independent instructions), at %.2f GHz\n", ghz);
    PROBE("vaddps zmm", 8, ONE, ACC8("vaddps"))
    PROBE("vmulps zmm", 8, ONE, ACC8("vmulps"))
    PROBE("vsqrtps zmm", 8, ONE, IND8("vsqrtps", "zmm"))
    PROBE("vsqrtps zmm of -1 (NaN result)", 8, MINUS_ONE, IND8("vsqrtps", "zmm"))
    PROBE("vsqrtps ymm", 8, ONE, IND8("vsqrtps", "ymm"))
    PROBE("vsqrtps xmm", 8, ONE, IND8("vsqrtps", "xmm"))
    PROBE("vdivps zmm", 8, ONE, ACC8("vdivps"))
    PROBE("vcmpltps zmm -> k", 8, ONE, CMPK8)
    PROBE("kandw", 8, ONE, KAND8)
    PROBE("vcmpltps ymm -> ymm (AVX2 mask)", 8, ONE, CMPY8)
    std::printf("latency (dependent chain), at %.2f GHz\n", ghz);
    PROBE("vaddps zmm", 1, ONE, "vaddps %%zmm8, %%zmm0, %%zmm0\n")
    PROBE("vmulps zmm", 1, ONE, "vmulps %%zmm8, %%zmm0, %%zmm0\n")
    PROBE("vsqrtps zmm", 1, ONE, "vsqrtps %%zmm0, %%zmm0\n")
    PROBE("vdivps zmm", 1, ONE, "vdivps %%zmm8, %%zmm0, %%zmm0\n")
    PROBE("vcmpltps zmm -> k, vblendmps {k}", 1, ONE, "vcmpltps %%zmm8, %%zmm0, %%k1\n vblendmps %%zmm8, %%zmm0, %%zmm0%{%%k1%}\n")
    PROBE("vcmpltps zmm -> k, kandw, vblendmps {k}", 1, ONE,
          "vcmpltps %%zmm8, %%zmm0, %%k1\n kandw %%k1, %%k2, %%k1\n vblendmps %%zmm8, %%zmm0, %%zmm0%{%%k1%}\n")
    PROBE("vcmpltps ymm, vblendvps ymm (AVX2)", 1, ONE,
          "vcmpltps %%ymm8, %%ymm0, %%ymm1\n vblendvps %%ymm1, %%ymm8, %%ymm0, %%ymm0\n")
}
