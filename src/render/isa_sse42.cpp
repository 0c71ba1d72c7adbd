// Kernels compiled for SSE4.2 (4 lanes), namespace rt::sse42.
#include "render/kernels_impl.h"

namespace rt {
extern constinit const Kernels kernels_sse42 = make_kernels<simd::Batch<xsimd::sse4_2>>(simd::Isa::sse42);
}
