// Probe kernels at width 1 (the scalar reference), plain x86-64, the probe camera and the table lookup.
#include "probes/probes_impl.h"

namespace rt {

extern const ProbeKernels probe_kernels_sse42;
extern const ProbeKernels probe_kernels_avx2;
extern const ProbeKernels probe_kernels_avx512;

CameraFrame probe_camera() {
    CameraFrame f;
    f.eye = {0, 0, 5};
    f.forward = {0, 0, -1};
    f.right = {1, 0, 0};
    f.up = {0, 1, 0};
    f.half_h = 0.57735026f;  // tan(30 degrees)
    f.half_w = f.half_h * 64.f / 48.f;
    f.width = 64;
    f.height = 48;
    return f;
}

const ProbeKernels& probe_kernels(simd::Isa isa) {
    static constinit const ProbeKernels scalar = make_probe_kernels<float>(simd::Isa::scalar);
    switch (isa) {
        case simd::Isa::sse42: return probe_kernels_sse42;
        case simd::Isa::avx2: return probe_kernels_avx2;
        case simd::Isa::avx512: return probe_kernels_avx512;
        case simd::Isa::scalar: break;
    }
    return scalar;
}

}  // namespace rt
