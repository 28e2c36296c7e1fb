#pragma once
// The tables a device sorter's kernels read for a batch, built on the device from the batch's offsets
// (list_plan.comp), so that no list size is read on the host and no table goes up: radix's tiles and
// RunMerger's table of the lists longer than a chunk. measure() counts the entries on the device and reads
// back their totals, which size the tables record() then writes.
#include <cstdint>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/gpu_sort_stats.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/vulkan_buffer.hpp"

namespace strata {

class DeviceLists;
class VulkanContext;

// A batch's tables: lists longer than `long_above` (at least `chunk`) are long, made of sorted runs of
// `chunk` that RunMerger merges, in outputs of `span` an invocation; with `tiles` (and `long_above` =
// `chunk`), runs of whole consecutive shorter lists of at most `chunk` segments and 256 lists (never
// crossing a block of 256 lists) are short tiles, and each chunk of a long list a tile.
struct ListPlanShape {
  uint32_t chunk = 0, long_above = 0, span = 1;
  bool tiles = false;
  uint32_t short_tiles = 0, chunk_tiles = 0;
  uint32_t long_lists = 0, long_elements = 0, spans = 0, longest = 0;
  uint32_t tile_count() const { return short_tiles + chunk_tiles; }
};

class ListPlan {
 public:
  static constexpr uint32_t kBlock = 256;  // list_plan.comp's kBlock: at most the lists a radix tile may pack

  explicit ListPlan(const VulkanContext& ctx);

  // Counts the entries of `dev`'s tables on the device, in a submission of its own, and reads back their
  // totals: with `tiles`, radix's tiles and their long lists (longer than `chunk`, which `long_above` must
  // equal); else only the lists longer than `long_above`, made of runs of `chunk`.
  ListPlanShape measure(const DeviceLists& dev, uint32_t chunk, uint32_t long_above, uint32_t span, bool tiles, GpuSortStats& stats);
  // Records the dispatches that write the tables of `shape` (measure()'s, on the same offsets; buffers grown
  // first), then a barrier.
  void record(VkCommandBuffer cmd, const DeviceLists& dev, const ListPlanShape& shape, GpuSortStats& stats);
  // The long lists' table written from the host instead (lists a kernel handed back, few as a rule), by
  // their count and first segment, in that order.
  ListPlanShape upload_long_lists(const std::vector<uint32_t>& counts, const std::vector<uint32_t>& firsts, uint32_t chunk,
                                  uint32_t span);

  const Buffer& tile_table() const { return tiles_; }
  const Buffer& long_lists() const { return longs_; }

 private:
  const VulkanContext& ctx_;
  ComputeKernel kernel_;
  TimestampQueries timer_;
  Buffer blocks_, totals_, tiles_, longs_, long_tiles_;
};

}  // namespace strata
