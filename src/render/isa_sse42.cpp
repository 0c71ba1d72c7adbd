// Kernels compiled for sse42 (filled in by the render layer).
