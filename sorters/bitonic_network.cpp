#include "sorters/bitonic_network.hpp"

#include <algorithm>

#include "core/error.hpp"
#include "core/segment.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"

#include "bitonic_compact.spv.h"
#include "bitonic_fill.spv.h"
#include "bitonic_step.spv.h"

namespace strata {

namespace {

struct SortRow {
  uint32_t base, log_size, list_begin, width, chunk_offset;
};
struct FillPush {
  uint32_t total, row_count;
};
struct CompactPush {
  uint32_t total, row_count, drop_tail;
};
struct StepPush {
  uint32_t active_end, final_begin, phase_shift, partner_bit;
};

}  // namespace

BitonicNetwork::BitonicNetwork(const VulkanContext& ctx)
    : ctx_(ctx),
      fill_(ctx, bitonic_fill_spv, 4, sizeof(FillPush), "bitonic_fill"),
      step_(ctx, bitonic_step_spv, 2, sizeof(StepPush), "bitonic_step"),
      compact_(ctx, bitonic_compact_spv, 5, sizeof(CompactPush), "bitonic_compact"),
      timer_(ctx, 2) {}

void BitonicNetwork::sort(std::vector<BitonicEntry> entries, const DeviceLists& dev, bool drop_tail, GpuSortStats& stats) {
  // A chunk's two sorting buffers within one binding and within what the kernels' heap (or the run's
  // budget) leaves, counting the buffers this network holds already, which a larger chunk replaces.
  const uint64_t binding = ctx_.limits().maxStorageBufferRange / sizeof(Segment);
  const uint64_t heap = (ctx_.kernel_heap_available() + sort_a_.size() + sort_b_.size()) / (2 * sizeof(Segment));
  const uint64_t capacity = std::min(binding, heap);
  std::size_t next = 0;
  while (next < entries.size()) {
    uint64_t elements = 0;
    std::size_t end = next;
    while (end < entries.size()) {
      const uint64_t e = uint64_t{entries[end].width} << entries[end].log_size;
      if (e > capacity)
        throw Error("bitonic: one scanline needs " + std::to_string(e) + " sorting elements, more than " +
                    (capacity == binding ? std::string("a storage buffer can hold on this device")
                                         : "the device memory left (" + std::to_string(heap * 2 * sizeof(Segment) >> 10) +
                                               " KiB, render.device_budget or the heap) holds twice") +
                    "; use more tiles (render.tiles)");
      if (elements + e > capacity) break;
      elements += e;
      ++end;
    }
    sort_chunk(std::vector<BitonicEntry>(entries.begin() + next, entries.begin() + end), elements, dev, drop_tail, stats);
    next = end;
  }
}

void BitonicNetwork::sort_chunk(std::vector<BitonicEntry> chunk, uint64_t elements, const DeviceLists& dev,
                                bool drop_tail, GpuSortStats& stats) {
  std::stable_sort(chunk.begin(), chunk.end(), [](const auto& a, const auto& b) { return a.log_size > b.log_size; });
  std::vector<SortRow> rows;
  uint32_t base = 0;
  for (const auto& c : chunk) {
    rows.push_back({base, c.log_size, c.list_begin, c.width, c.chunk_offset});
    base += c.width << c.log_size;
  }
  // Chunks are separate submissions, so no chunk's table or buffers are replaced while an earlier one
  // still runs.
  upload_array<SortRow>(ctx_, rows_, rows, "bitonic row table");
  ensure_capacity(ctx_, sort_a_, elements * sizeof(Segment), "bitonic sorting buffer");
  ensure_capacity(ctx_, sort_b_, elements * sizeof(Segment), "bitonic sorting buffer");

  const uint32_t max_log = rows.front().log_size;
  largest_ = std::max<uint64_t>(largest_, uint64_t{1} << max_log);
  ctx_.run([&](VkCommandBuffer cmd) {
    timer_.reset(cmd);
    timer_.write(cmd, 0);
    const FillPush fp{static_cast<uint32_t>(elements), static_cast<uint32_t>(rows.size())};
    const uint64_t bytes = elements * sizeof(Segment);
    fill_.dispatch(cmd, {&dev.segments(), &dev.offsets(), &rows_, &sort_a_}, &fp, elements, {bytes, bytes});
    compute_barrier(cmd);
    ++stats.dispatches;
    ++stats.passes;
    stats.elements += elements;

    const Buffer* bufs[2] = {&sort_a_, &sort_b_};
    int from = 0;
    for (uint32_t phase = 0; phase < max_log; ++phase) {
      // Entries of exactly 2^(phase+1) are in their last phase; shorter ones are done.
      uint32_t active_end = 0, final_begin = 0;
      for (const auto& r : rows) {
        const uint32_t end = r.base + (r.width << r.log_size);
        if (r.log_size > phase + 1) final_begin = end;
        if (r.log_size >= phase + 1) active_end = end;
      }
      for (int step = static_cast<int>(phase); step >= 0; --step) {
        const StepPush sp{active_end, final_begin, phase + 1, 1u << step};
        step_.dispatch(cmd, {bufs[from], bufs[1 - from]}, &sp, active_end,
                       {uint64_t{active_end} * sizeof(Segment), uint64_t{active_end} * sizeof(Segment)});
        compute_barrier(cmd);
        from = 1 - from;
        ++stats.passes;
        ++stats.dispatches;
        stats.elements += active_end;
      }
    }
    const CompactPush cp{static_cast<uint32_t>(elements), static_cast<uint32_t>(rows.size()), drop_tail ? 1u : 0u};
    compact_.dispatch(cmd, {&sort_a_, &sort_b_, &rows_, &dev.offsets(), &dev.segments()}, &cp, elements, {bytes, bytes});
    compute_barrier(cmd);
    ++stats.dispatches;
    ++stats.passes;
    stats.elements += elements;
    timer_.write(cmd, 1);
  });
  stats.device_seconds += timer_.seconds(0, 1);
}

}  // namespace strata
