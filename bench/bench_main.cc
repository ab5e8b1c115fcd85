// Entry point shared by the socnav Google Benchmark binaries: the processes' malloc settings, then
// Google Benchmark's own main.
#include <benchmark/benchmark.h>

#include <cstdio>

#include "common/malloc_tuning.h"

int main(int argc, char** argv) {
  const auto tuning = socnav::common::TuneMallocForLargeBuffers();
  std::fprintf(stderr, "%s\n", socnav::common::DescribeMallocTuning(tuning).c_str());
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
