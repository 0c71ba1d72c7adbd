// The one Google Benchmark main of raylanes_bench.
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
