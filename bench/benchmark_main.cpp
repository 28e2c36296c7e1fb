#include "bench/benchmark_main.hpp"

#include <benchmark/benchmark.h>

#include <cstdio>

#include "core/pipeline/provenance.hpp"

namespace strata::bench {

int run_benchmarks(int argc, char** argv, void (*register_all)(), VulkanContext* vulkan) {
  benchmark::Initialize(&argc, argv);
  register_all();
  if (vulkan) {
    const auto dev = vulkan->describe();
    benchmark::AddCustomContext("vulkan_device", dev["name"].get<std::string>() + " / " + dev["driver"].get<std::string>());
  }
  benchmark::AddCustomContext("cpu", cpu_model());
  benchmark::AddCustomContext("load_average_at_start", std::to_string(load_average_1min()));
  benchmark::AddCustomContext("git_commit", build_info().git_commit);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::fprintf(stderr, "load average at end: %.2f\n", load_average_1min());
  return 0;
}

}  // namespace strata::bench
