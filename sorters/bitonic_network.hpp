#pragma once
#include <cstdint>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/vulkan_buffer.hpp"
#include "core/vulkan/gpu_sort_stats.hpp"

namespace strata {

struct Batch;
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

  // Entries from the host, their row table sent up. `drop_tail`: what lies beyond an entry's window
  // becomes nulls (truncation).
  void sort(std::vector<BitonicEntry> entries, const DeviceLists& dev, bool drop_tail, GpuSortStats& stats);
  // chunked_bitonic's entries: every list of the batch cut into windows of `chunk` (a power of two), each
  // padded to its own power of two, the row table built on the device from the offsets
  // (bitonic_plan.comp); only a list that fills a submission on its own has its windows sent up as
  // entries. A run of lists sorted there is then a run of sorted `chunk`s. A batch without host lists
  // (their sizes left on the device) is laid out from the device's count.
  void sort_windows(const Batch& batch, uint32_t chunk, const DeviceLists& dev, GpuSortStats& stats);
  uint64_t largest_sort() const { return largest_; }
  // Since construction: submissions of the network, rows sent up from the host, rows built on the device.
  uint64_t submissions() const { return submissions_; }
  uint64_t rows_sent() const { return rows_sent_; }
  uint64_t rows_built() const { return rows_built_; }

 private:
  // A submission's sorting buffer: its rows and elements, all and of each log size.
  struct Layout {
    uint32_t rows = 0;
    uint64_t elements = 0;
    std::vector<uint64_t> by_log;
    std::vector<uint32_t> rows_by_log;
    // A row of `count` lists or windows of 2^log_size.
    void add(uint32_t log_size, uint64_t count);
    uint64_t elements_of(uint32_t log_size) const { return log_size < by_log.size() ? by_log[log_size] : 0; }
    uint32_t rows_of(uint32_t log_size) const { return log_size < rows_by_log.size() ? rows_by_log[log_size] : 0; }
  };
  template <class RecordRows>
  void run(const Layout& layout, RecordRows&& record_rows, const DeviceLists& dev, bool drop_tail, GpuSortStats& stats);
  void sort_chunk(std::vector<BitonicEntry> chunk, const DeviceLists& dev, bool drop_tail, GpuSortStats& stats);
  // Lists [list_lo, list_hi) of the batch in one submission of `layout`, their rows built on the device;
  // `counted`: count_layout() has just counted these lists, so its block prefixes are used as they stand.
  void sort_planned(uint32_t list_lo, uint32_t list_hi, uint32_t log_chunk, const Layout& layout, const DeviceLists& dev,
                    GpuSortStats& stats, bool counted);
  // The layout of the batch's first `count` lists in windows of 2^log_chunk, counted on the device.
  Layout count_layout(uint32_t count, uint32_t log_chunk, const DeviceLists& dev, GpuSortStats& stats);
  void ensure_plan_buffers(uint32_t blocks, uint32_t fields);
  void record_plan_count(VkCommandBuffer cmd, uint32_t list_lo, uint32_t list_hi, uint32_t blocks, uint32_t log_chunk,
                         const DeviceLists& dev, GpuSortStats& stats);
  struct Room {
    uint64_t elements_max, bytes;
    bool fits(uint64_t elements, uint64_t rows) const;
  };
  Room room(uint64_t reserved) const;
  uint64_t plan_bytes(uint32_t lists, uint32_t fields) const;

  const VulkanContext& ctx_;
  ComputeKernel fill_, step_, compact_, plan_;
  TimestampQueries timer_;
  Buffer rows_, sort_a_, sort_b_, plan_blocks_, plan_totals_;
  uint64_t largest_ = 0, submissions_ = 0, rows_sent_ = 0, rows_built_ = 0;
};

}  // namespace strata
