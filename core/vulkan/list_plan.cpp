#include "core/vulkan/list_plan.hpp"

#include <algorithm>
#include <string>

#include "core/error.hpp"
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
// list_plan.comp's kFields: short tiles, long lists, their segments, spans, chunk tiles, and the longest long list
constexpr uint32_t kFields = 6;

uint32_t ceil_div(uint32_t n, uint32_t d) { return (n + d - 1) / d; }

}  // namespace

ListPlan::ListPlan(const VulkanContext& ctx) : ctx_(ctx), kernel_(ctx, list_plan_spv, 6, sizeof(Push), "list_plan"), timer_(ctx, 2) {}

ListPlanShape ListPlan::measure(const DeviceLists& dev, uint32_t chunk, uint32_t long_above, uint32_t span, bool tiles, GpuSortStats& stats) {
  // A list between the two would fit no tile and be no long list: both walks would stop on it for good.
  if (tiles && long_above != chunk) throw Error("internal: a tile plan's long lists are those longer than its chunk");
  ListPlanShape s;
  s.chunk = chunk, s.long_above = std::max(chunk, long_above), s.span = span, s.tiles = tiles;
  const uint32_t lists = dev.list_count();
  const uint32_t blocks = ceil_div(lists, kBlock);
  ensure_capacity(ctx_, blocks_, std::max<uint64_t>(1, blocks) * kFields * sizeof(uint32_t), "list plan block sums");
  ensure_capacity(ctx_, totals_, kFields * sizeof(uint32_t), "list plan totals");
  // The tables are bound, not written, until record() sizes them.
  ensure_capacity(ctx_, tiles_, 16, "radix tile table");
  ensure_capacity(ctx_, longs_, 16, "long-list table");
  ensure_capacity(ctx_, long_tiles_, 8, "long-list chunk tiles");
  const uint64_t offsets = (uint64_t{lists} + 1) * sizeof(uint32_t), sums = uint64_t{blocks} * kFields * sizeof(uint32_t);
  ctx_.run([&](VkCommandBuffer cmd) {
    timer_.reset(cmd);
    timer_.write(cmd, 0);
    // An empty batch still gets its totals (zero).
    vkCmdFillBuffer(cmd, totals_.handle(), 0, kFields * sizeof(uint32_t), 0);
    compute_barrier(cmd);
    if (lists > 0) {
      Push p{lists, blocks, kCount, s.chunk, s.long_above, s.span, tiles ? 1u : 0u, 0, 0};
      kernel_.dispatch(cmd, {&dev.offsets(), &blocks_, &totals_, &tiles_, &longs_, &long_tiles_}, &p, blocks, {offsets, sums});
      compute_barrier(cmd);
      p.mode = kScan;
      kernel_.dispatch(cmd, {&dev.offsets(), &blocks_, &totals_, &tiles_, &longs_, &long_tiles_}, &p, ComputeKernel::kLocalSize,
                       {sums, sums + kFields * sizeof(uint32_t)});
      compute_barrier(cmd);
      stats.dispatches += 2;
    }
    timer_.write(cmd, 1);
  });
  stats.device_seconds += timer_.seconds(0, 1);
  uint32_t found[kFields] = {};
  download(ctx_, totals_, 0, found, sizeof found);
  s.short_tiles = found[0], s.long_lists = found[1], s.long_elements = found[2], s.spans = found[3], s.chunk_tiles = found[4];
  s.longest = found[5];
  return s;
}

void ListPlan::record(VkCommandBuffer cmd, const DeviceLists& dev, const ListPlanShape& shape, GpuSortStats& stats) {
  const uint32_t lists = dev.list_count();
  const uint32_t blocks = ceil_div(lists, kBlock);
  ensure_capacity(ctx_, tiles_, std::max<uint64_t>(1, shape.tile_count()) * 16, "radix tile table");
  ensure_capacity(ctx_, longs_, std::max<uint64_t>(1, shape.long_lists) * 16, "long-list table");
  ensure_capacity(ctx_, long_tiles_, std::max<uint64_t>(1, shape.long_lists) * 8, "long-list chunk tiles");
  // Radix reads the tiles in this submission: a slot the device did not write is an empty tile, never
  // stale data.
  if (shape.tile_count() > 0) {
    vkCmdFillBuffer(cmd, tiles_.handle(), 0, uint64_t{shape.tile_count()} * 16, 0);
    compute_barrier(cmd);
  }
  if (lists == 0) return;
  Push p{lists, blocks, kWrite, shape.chunk, shape.long_above, shape.span, shape.tiles ? 1u : 0u, shape.tile_count(), shape.long_lists};
  const uint64_t offsets = (uint64_t{lists} + 1) * sizeof(uint32_t), sums = uint64_t{blocks} * kFields * sizeof(uint32_t);
  const uint64_t entries = uint64_t{shape.short_tiles} * 16 + uint64_t{shape.long_lists} * 24;
  auto dispatch = [&](Mode mode, uint64_t invocations, Traffic traffic) {
    p.mode = mode;
    kernel_.dispatch(cmd, {&dev.offsets(), &blocks_, &totals_, &tiles_, &longs_, &long_tiles_}, &p, invocations, traffic);
    compute_barrier(cmd);
    ++stats.dispatches;
  };
  dispatch(kWrite, blocks, {offsets + sums, entries});
  if (shape.chunk_tiles > 0)
    dispatch(kChunks, shape.chunk_tiles, {uint64_t{shape.chunk_tiles} * 24, uint64_t{shape.chunk_tiles} * 16});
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
