#pragma once
// The tables a device sorter's kernels read for a batch, built on the device from the batch's offsets
// (list_plan.comp), so that a frame whose lists are on the device sends no table up: radix's tiles and
// RunMerger's table of the lists longer than a chunk. The host, which has every list's count, works out
// only how many entries each table gets (shape()), and checks afterwards that the device found as many.
#include <cstdint>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/gpu_sort_stats.hpp"
#include "core/vulkan/vulkan_buffer.hpp"

namespace strata {

struct Batch;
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

  // From the host's counts. Radix's tiles and their long lists (longer than `chunk`).
  static ListPlanShape tiles(const Batch& batch, uint32_t chunk, uint32_t span);
  // Only the lists longer than `long_above`, made of runs of `chunk`.
  static ListPlanShape long_lists(const Batch& batch, uint32_t chunk, uint32_t long_above, uint32_t span);
  // Records the dispatches that build `shape`'s tables from `dev`'s offsets (buffers grown first), then a
  // barrier.
  void record(VkCommandBuffer cmd, const DeviceLists& dev, const ListPlanShape& shape, GpuSortStats& stats);
  // Once those commands ran: an error if the device found other totals than the host's counts.
  void check(const ListPlanShape& shape) const;
  // The long lists' table written from the host instead (lists a kernel handed back, few as a rule), by
  // their count and first segment, in that order.
  ListPlanShape upload_long_lists(const std::vector<uint32_t>& counts, const std::vector<uint32_t>& firsts, uint32_t chunk,
                                  uint32_t span);

  const Buffer& tile_table() const { return tiles_; }
  const Buffer& long_lists() const { return longs_; }

 private:
  static ListPlanShape shape(const Batch& batch, uint32_t chunk, uint32_t long_above, uint32_t span, bool tiles);
  const VulkanContext& ctx_;
  ComputeKernel kernel_;
  Buffer blocks_, totals_, tiles_, longs_, long_tiles_;
};

}  // namespace strata
