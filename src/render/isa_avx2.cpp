// Kernels compiled for AVX2 + FMA (8 lanes), namespace rt::avx2.
// SIMD: FMA is available but never contracted into (-ffp-contract=off): identical images across widths.
#include "render/kernels_impl.h"

namespace rt {
extern constinit const Kernels kernels_avx2 = make_kernels<simd::Batch<xsimd::fma3<xsimd::avx2>>>(simd::Isa::avx2);
}
