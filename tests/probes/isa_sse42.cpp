// Probe kernels compiled for SSE4.2 (4 lanes), namespace rt::sse42, with the flags of src/render/isa_sse42.cpp.
#include "probes/probes_impl.h"

namespace rt {
extern constinit const ProbeKernels probe_kernels_sse42 =
    make_probe_kernels<simd::Batch<xsimd::sse4_2>>(simd::Isa::sse42);
}
