// Kernels at width 1 (the scalar reference), plain x86-64, and the table lookup.
#include "render/kernels_impl.h"

namespace rt {

extern const Kernels kernels_sse42;
extern const Kernels kernels_avx2;
extern const Kernels kernels_avx512;

const Kernels& kernels_for(simd::Isa isa) {
    static constinit const Kernels scalar = make_kernels<float>(simd::Isa::scalar);
    switch (isa) {
        case simd::Isa::sse42: return kernels_sse42;
        case simd::Isa::avx2: return kernels_avx2;
        case simd::Isa::avx512: return kernels_avx512;
        case simd::Isa::scalar: break;
    }
    return scalar;
}

}  // namespace rt
