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

// `width` consecutive lists of a batch (batch-local index `list_begin`), each padded to 2^log_size in the
// sorting buffer; for lists longer than that, the window [chunk_offset, chunk_offset + 2^log_size).
struct BitonicEntry {
  uint32_t log_size, list_begin, width, chunk_offset;
};

// Kipfer's multi-pass bitonic network over padded entries of a batch's device lists: fill (with null
// padding), one dispatch per (phase, step) ping-ponging between two buffers, compact back in place.
// Every entry runs in the same passes: entries are laid out by decreasing size, so those still merging
// are a prefix of the buffer. Entries are gathered into submissions whose buffers fit one binding.
class BitonicNetwork {
 public:
  explicit BitonicNetwork(const VulkanContext& ctx);

  // `drop_tail`: what lies beyond an entry's window becomes nulls (truncation).
  void sort(std::vector<BitonicEntry> entries, const DeviceLists& dev, bool drop_tail, GpuSortStats& stats);
  uint64_t largest_sort() const { return largest_; }

 private:
  void sort_chunk(std::vector<BitonicEntry> chunk, uint64_t elements, const DeviceLists& dev, bool drop_tail,
                  GpuSortStats& stats);

  const VulkanContext& ctx_;
  ComputeKernel fill_, step_, compact_;
  TimestampQueries timer_;
  Buffer rows_, sort_a_, sort_b_;
  uint64_t largest_ = 0;
};

}  // namespace strata
