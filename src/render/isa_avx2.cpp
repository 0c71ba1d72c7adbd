// Kernels compiled for avx2 (filled in by the render layer).
