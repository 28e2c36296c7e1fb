#pragma once
// The main of every Google Benchmark executable here: the machine's provenance (CPU, Vulkan device, git
// commit, load average at start and end) in the JSON context, then the benchmarks `register_all` adds.
#include "core/vulkan/vulkan_context.hpp"

namespace strata::bench {

int run_benchmarks(int argc, char** argv, void (*register_all)(), VulkanContext* vulkan = nullptr);

}  // namespace strata::bench
