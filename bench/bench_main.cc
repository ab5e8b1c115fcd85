// Entry point shared by the socnav Google Benchmark binaries.
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
