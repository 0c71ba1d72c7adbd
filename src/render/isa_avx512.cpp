// Kernels compiled for AVX-512 F/CD/DQ/BW (16 lanes), namespace rt::avx512.
// SIMD: the lane type is xsimd's avx512dq: 8.1's avx512bw integer select does not compile (it
// instantiates the 8- and 16-bit blends for 32-bit lanes); BW is still required and enabled.
#include "render/kernels_impl.h"

namespace rt {
extern constinit const Kernels kernels_avx512 = make_kernels<simd::Batch<xsimd::avx512dq>>(simd::Isa::avx512);
}
