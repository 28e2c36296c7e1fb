#pragma once
#include <cstdint>

#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/vulkan_buffer.hpp"
#include "core/vulkan/gpu_sort_stats.hpp"
#include "core/vulkan/list_plan.hpp"

namespace strata {

class DeviceLists;
class VulkanContext;

// Merges, on the device, lists made of sorted runs of `run` elements (the last one shorter) into single
// sorted runs: ⌈log2(n/run)⌉ passes, each a merge path (chunked_merge.comp: an invocation merges up to 16
// consecutive outputs after one search), ping-ponging through a scratch buffer that holds only these lists.
class RunMerger {
 public:
  explicit RunMerger(const VulkanContext& ctx);

  // Outputs one invocation merges for runs of `run`: what a ListPlanShape's `span` must be.
  static uint32_t span_for(uint32_t run);
  // The long lists of `shape` (each longer than `run`, its chunk), from `plan`'s table. With `key_bits` < 32
  // the runs are ordered by the top `key_bits` of the depth key alone (radix's quantised keys), stable,
  // and so is the merge; with 32, by the whole visibility order.
  void merge(const ListPlan& plan, const ListPlanShape& shape, uint32_t run, const DeviceLists& dev, GpuSortStats& stats,
             uint32_t key_bits = 32);
  uint64_t passes() const { return passes_; }

 private:
  const VulkanContext& ctx_;
  ComputeKernel merge_;
  TimestampQueries timer_;
  Buffer scratch_;
  uint64_t passes_ = 0;
};

}  // namespace strata
