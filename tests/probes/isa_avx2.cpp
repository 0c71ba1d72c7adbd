// Probe kernels compiled for AVX2 + FMA (8 lanes), namespace rt::avx2, with the flags of src/render/isa_avx2.cpp.
#include "probes/probes_impl.h"

namespace rt {
extern constinit const ProbeKernels probe_kernels_avx2 =
    make_probe_kernels<simd::Batch<xsimd::fma3<xsimd::avx2>>>(simd::Isa::avx2);
}
