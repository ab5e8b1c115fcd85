// Entry point shared by the socnav Google Benchmark binaries: the processes' malloc settings, the
// commit and build in the benchmark's context (provenance of every figure), then Google
// Benchmark's own main.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

#include "common/build_info.h"
#include "common/process/malloc_tuning.h"

int main(int argc, char** argv) {
  const auto tuning = socnav::common::process::TuneMallocForLargeBuffers();
  std::fprintf(stderr, "%s\n", socnav::common::process::DescribeMallocTuning(tuning).c_str());
  benchmark::AddCustomContext("socnav_commit", std::string(socnav::common::BuildCommit()));
  benchmark::AddCustomContext("socnav_build", std::string(socnav::common::BuildPreset()));
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
