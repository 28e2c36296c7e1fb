#pragma once
#include <cstdint>
#include <vector>

#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/vulkan_buffer.hpp"
#include "core/vulkan/gpu_sort_stats.hpp"

namespace strata {

class DeviceLists;
class VulkanContext;

// Merges, on the device, lists made of sorted runs of `run` elements (the last one shorter) into single
// sorted runs: ⌈log2(n/run)⌉ passes, each a merge path (chunked_merge.comp: an invocation merges up to 16
// consecutive outputs after one search), ping-ponging through a scratch buffer that holds only these lists.
class RunMerger {
 public:
  explicit RunMerger(const VulkanContext& ctx);

  // The lists to merge, by their length and first segment (batch-local), each longer than `run`. With
  // `key_bits` < 32 the runs are ordered by the top `key_bits` of the depth key alone (radix's quantised
  // keys), stable, and so is the merge; with 32, by the whole visibility order.
  void merge(const std::vector<uint32_t>& counts, const std::vector<uint32_t>& firsts, uint32_t run,
             const DeviceLists& dev, GpuSortStats& stats, uint32_t key_bits = 32);
  uint64_t passes() const { return passes_; }

 private:
  const VulkanContext& ctx_;
  ComputeKernel merge_;
  TimestampQueries timer_;
  Buffer table_, scratch_;
  uint64_t passes_ = 0;
};

}  // namespace strata
