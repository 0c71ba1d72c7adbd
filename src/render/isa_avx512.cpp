// Kernels compiled for avx512 (filled in by the render layer).
