#include "core/vulkan/list_plan.hpp"

#include <algorithm>
#include <string>

#include "core/batch.hpp"
#include "core/error.hpp"
#include "core/segment_lists.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"

#include "list_plan.spv.h"

namespace strata {

namespace {

struct Push {
  uint32_t list_count, block_count, mode, chunk, long_above, span, tiles_on, tile_capacity, long_capacity;
};
enum Mode : uint32_t { kCount, kScan, kWrite, kChunks };
constexpr uint32_t kFields = 5;  // list_plan.comp's kFields: short tiles, long lists, their segments, spans, chunk tiles

uint32_t ceil_div(uint32_t n, uint32_t d) { return (n + d - 1) / d; }

}  // namespace

ListPlan::ListPlan(const VulkanContext& ctx) : ctx_(ctx), kernel_(ctx, list_plan_spv, 6, sizeof(Push), "list_plan") {}

ListPlanShape ListPlan::tiles(const Batch& batch, uint32_t chunk, uint32_t span) { return shape(batch, chunk, chunk, span, true); }

ListPlanShape ListPlan::long_lists(const Batch& batch, uint32_t chunk, uint32_t long_above, uint32_t span) {
  return shape(batch, chunk, std::max(chunk, long_above), span, false);
}

ListPlanShape ListPlan::shape(const Batch& batch, uint32_t chunk, uint32_t long_above, uint32_t span, bool tiles) {
  // A list between the two would fit no tile and be no long list: both walks would stop on it for good.
  if (tiles && long_above != chunk) throw Error("internal: a tile plan's long lists are those longer than its chunk");
  ListPlanShape s;
  s.chunk = chunk, s.long_above = long_above, s.span = span, s.tiles = tiles;
  const SegmentLists& lists = *batch.lists;
  auto size = [&](std::size_t i) { return static_cast<uint32_t>(lists.list_size(i)); };
  for (std::size_t block = batch.list_begin; block < batch.list_end; block += kBlock) {
    const std::size_t end = std::min<std::size_t>(block + kBlock, batch.list_end);
    std::size_t i = block;
    while (i < end) {
      const uint32_t n = size(i);
      if (n > long_above) {
        ++s.long_lists;
        s.long_elements += n;
        s.spans += ceil_div(n, span);
        s.longest = std::max(s.longest, n);
        if (tiles) s.chunk_tiles += ceil_div(n, chunk);
        ++i;
      } else if (!tiles) {
        ++i;
      } else {
        std::size_t e = i;
        uint32_t total = 0;
        while (e < end && size(e) <= chunk && total + size(e) <= chunk) total += size(e++);
        if (total > 1) ++s.short_tiles;
        i = e;
      }
    }
  }
  return s;
}

void ListPlan::record(VkCommandBuffer cmd, const DeviceLists& dev, const ListPlanShape& shape, GpuSortStats& stats) {
  const uint32_t lists = dev.list_count();
  const uint32_t blocks = ceil_div(lists, kBlock);
  ensure_capacity(ctx_, blocks_, std::max<uint64_t>(1, blocks) * kFields * sizeof(uint32_t), "list plan block sums");
  ensure_capacity(ctx_, totals_, kFields * sizeof(uint32_t), "list plan totals");
  ensure_capacity(ctx_, tiles_, std::max<uint64_t>(1, shape.tile_count()) * 16, "radix tile table");
  ensure_capacity(ctx_, longs_, std::max<uint64_t>(1, shape.long_lists) * 16, "long-list table");
  ensure_capacity(ctx_, long_tiles_, std::max<uint64_t>(1, shape.long_lists) * 8, "long-list chunk tiles");
  // An empty batch still gets its totals (zero) for check(). Radix reads the tiles in this submission, before
  // check() can compare the totals, so a slot the device did not write is an empty tile, never stale data.
  vkCmdFillBuffer(cmd, totals_.handle(), 0, kFields * sizeof(uint32_t), 0);
  if (shape.tile_count() > 0) vkCmdFillBuffer(cmd, tiles_.handle(), 0, uint64_t{shape.tile_count()} * 16, 0);
  compute_barrier(cmd);
  if (lists == 0) return;
  Push p{lists, blocks, kCount, shape.chunk, shape.long_above, shape.span, shape.tiles ? 1u : 0u, shape.tile_count(), shape.long_lists};
  const uint64_t offsets = (uint64_t{lists} + 1) * sizeof(uint32_t), sums = uint64_t{blocks} * kFields * sizeof(uint32_t);
  const uint64_t entries = uint64_t{shape.short_tiles} * 16 + uint64_t{shape.long_lists} * 24;
  auto dispatch = [&](Mode mode, uint64_t invocations, Traffic traffic) {
    p.mode = mode;
    kernel_.dispatch(cmd, {&dev.offsets(), &blocks_, &totals_, &tiles_, &longs_, &long_tiles_}, &p, invocations, traffic);
    compute_barrier(cmd);
    ++stats.dispatches;
  };
  dispatch(kCount, blocks, {offsets, sums});
  dispatch(kScan, ComputeKernel::kLocalSize, {sums, sums + kFields * sizeof(uint32_t)});
  dispatch(kWrite, blocks, {offsets + sums, entries});
  if (shape.chunk_tiles > 0)
    dispatch(kChunks, shape.chunk_tiles, {uint64_t{shape.chunk_tiles} * 24, uint64_t{shape.chunk_tiles} * 16});
}

void ListPlan::check(const ListPlanShape& shape) const {
  uint32_t found[kFields] = {};
  download(ctx_, totals_, 0, found, sizeof found);
  const uint32_t planned[kFields] = {shape.short_tiles, shape.long_lists, shape.long_elements, shape.spans, shape.chunk_tiles};
  static const char* const names[kFields] = {"short tiles", "long lists", "long-list segments", "merge spans", "chunk tiles"};
  for (uint32_t k = 0; k < kFields; ++k)
    if (found[k] != planned[k])
      throw Error(std::string("internal: the device's list plan found ") + std::to_string(found[k]) + " " + names[k] +
                  " where the host counted " + std::to_string(planned[k]));
}

ListPlanShape ListPlan::upload_long_lists(const std::vector<uint32_t>& counts, const std::vector<uint32_t>& firsts, uint32_t chunk,
                                          uint32_t span) {
  ListPlanShape s;
  s.chunk = s.long_above = chunk, s.span = span;
  std::vector<uint32_t> table;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    table.insert(table.end(), {s.long_elements, firsts[i], counts[i], s.spans});
    ++s.long_lists;
    s.long_elements += counts[i];
    s.spans += ceil_div(counts[i], span);
    s.longest = std::max(s.longest, counts[i]);
  }
  if (!table.empty()) upload_array<uint32_t>(ctx_, longs_, table, "long-list table");
  return s;
}

}  // namespace strata
