// The main() of the benchmarks that run with the allocator tuned as every Terrascope executable
// runs (freed memory stays in the heap: fresh pages cost ~14 µs each on these VMs).

#include <benchmark/benchmark.h>

#include "core/base/allocator_tuning.hpp"

int main(int argc, char** argv) {
  terrascope::configure_allocator_for_streaming();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
