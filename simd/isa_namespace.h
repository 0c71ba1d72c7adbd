// Per-ISA namespaces: every template body is compiled once per ISA, each copy in its own namespace.
#pragma once

/// The build gives each per-ISA translation unit its own RT_ISA_NAME (sse42, avx2, avx512);
/// everything else is compiled as `base` (plain x86-64). Code between RT_ISA_BEGIN and
/// RT_ISA_END lands in `rt::<name>`, so the linker can never merge an AVX-512 copy of an
/// inline function with the SSE copy and run AVX-512 code on a CPU without it.
#ifndef RT_ISA_NAME
#define RT_ISA_NAME base
#endif

#define RT_ISA_BEGIN inline namespace RT_ISA_NAME {
#define RT_ISA_END }

/// Forces inlining of a kernel called from a SIMD loop: a call spills every vector register the
/// caller holds (GCC declines to inline large bodies with several call sites on its own).
#define RT_INLINE [[gnu::always_inline]] inline
/// The same for a lambda called in a hot loop (GCC's attribute syntax for lambdas).
#define RT_INLINE_LAMBDA __attribute__((always_inline))
