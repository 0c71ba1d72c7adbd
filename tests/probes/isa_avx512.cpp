// Probe kernels compiled for AVX-512 (16 lanes), namespace rt::avx512, with the flags of src/render/isa_avx512.cpp.
// SIMD: the same lane type as there, xsimd's avx512dq (why: src/render/isa_avx512.cpp).
#include "probes/probes_impl.h"

namespace rt {
extern constinit const ProbeKernels probe_kernels_avx512 =
    make_probe_kernels<simd::Batch<xsimd::avx512dq>>(simd::Isa::avx512);
}
