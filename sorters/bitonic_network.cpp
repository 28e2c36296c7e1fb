#include "sorters/bitonic_network.hpp"

#include <algorithm>
#include <bit>

#include "core/batch.hpp"
#include "core/error.hpp"
#include "core/segment.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"

#include "bitonic_compact.spv.h"
#include "bitonic_fill.spv.h"
#include "bitonic_plan.spv.h"
#include "bitonic_step.spv.h"

namespace strata {

namespace {

struct SortRow {
  uint32_t base, log_size, list_begin, width, chunk_offset, one_list;
};
static_assert(sizeof(SortRow) == 24, "bitonic_rows.glsl's SortRow, bitonic_plan.comp's six words");
struct FillPush {
  uint32_t total, row_count;
};
struct CompactPush {
  uint32_t total, row_count, drop_tail;
};
struct StepPush {
  uint32_t active_end, final_begin, phase_shift, partner_bit;
};
struct PlanPush {
  uint32_t list_lo, list_hi, block_count, mode, log_chunk, row_capacity;
};
enum PlanMode : uint32_t { kCount, kScan, kWrite };
constexpr uint32_t kPlanBlock = 256;  // bitonic_plan.comp's kBlock

// A list of n segments in windows of 2^log_chunk, as bitonic_plan.comp cuts it: its windows that pad to
// a whole chunk, and the log size of a shorter last window of two or more segments (0: none).
struct Windows {
  uint32_t whole = 0, last = 0;
};
Windows windows_of(uint32_t n, uint32_t log_chunk) {
  Windows w;
  if (n < 2) return w;
  w.whole = n >> log_chunk;
  const uint32_t r = n & ((1u << log_chunk) - 1);
  if (r >= 2) {
    const uint32_t c = static_cast<uint32_t>(std::bit_width(r - 1));
    if (c == log_chunk) ++w.whole;
    else w.last = c;
  }
  return w;
}

}  // namespace

void BitonicNetwork::Layout::add(uint32_t log_size, uint64_t count) {
  if (by_log.size() <= log_size) by_log.resize(log_size + 1, 0), rows_by_log.resize(log_size + 1, 0);
  by_log[log_size] += count << log_size;
  ++rows_by_log[log_size];
  elements += count << log_size;
  ++rows;
}

BitonicNetwork::BitonicNetwork(const VulkanContext& ctx)
    : ctx_(ctx),
      fill_(ctx, bitonic_fill_spv, 4, sizeof(FillPush), "bitonic_fill"),
      step_(ctx, bitonic_step_spv, 2, sizeof(StepPush), "bitonic_step"),
      compact_(ctx, bitonic_compact_spv, 5, sizeof(CompactPush), "bitonic_compact"),
      plan_(ctx, bitonic_plan_spv, 4, sizeof(PlanPush), "bitonic_plan"),
      timer_(ctx, 2) {}

// What a submission may take: its sorting buffers' elements within one binding, and the bytes of those two
// buffers and its row table within what the kernels' heap (or the run's budget) leaves after `reserved`,
// counting the buffers this network holds already, which a larger submission replaces.
BitonicNetwork::Room BitonicNetwork::room(uint64_t reserved) const {
  const uint64_t held = ctx_.kernel_heap_available() + sort_a_.size() + sort_b_.size() + rows_.size();
  return {ctx_.limits().maxStorageBufferRange / sizeof(Segment), held > reserved ? held - reserved : 0};
}

bool BitonicNetwork::Room::fits(uint64_t elements, uint64_t rows) const {
  return elements <= elements_max && elements * 2 * sizeof(Segment) + rows * sizeof(SortRow) <= bytes;
}

void BitonicNetwork::sort(std::vector<BitonicEntry> entries, const DeviceLists& dev, bool drop_tail, GpuSortStats& stats) {
  const Room room = this->room(0);
  std::size_t next = 0;
  while (next < entries.size()) {
    uint64_t elements = 0;
    std::size_t end = next;
    while (end < entries.size()) {
      const uint64_t e = uint64_t{entries[end].width} << entries[end].log_size;
      if (!room.fits(e, 1))
        throw Error("bitonic network: one entry (a scanline's lists, or a chunk of a list) needs " + std::to_string(e) +
                    " sorting elements, more than " +
                    (e > room.elements_max ? std::string("a storage buffer can hold on this device")
                                           : "the device memory left (" + std::to_string(room.bytes >> 10) +
                                                 " KiB, render.device_budget or the heap) holds twice") +
                    "; use more tiles (render.tiles) or a smaller chunk");
      if (!room.fits(elements + e, end - next + 1)) break;
      elements += e;
      ++end;
    }
    sort_chunk(std::vector<BitonicEntry>(entries.begin() + next, entries.begin() + end), dev, drop_tail, stats);
    next = end;
  }
}

void BitonicNetwork::sort_chunk(std::vector<BitonicEntry> chunk, const DeviceLists& dev, bool drop_tail, GpuSortStats& stats) {
  std::stable_sort(chunk.begin(), chunk.end(), [](const auto& a, const auto& b) { return a.log_size > b.log_size; });
  std::vector<SortRow> rows;
  Layout layout;
  for (const auto& c : chunk) {
    rows.push_back({static_cast<uint32_t>(layout.elements), c.log_size, c.list_begin, c.width, c.chunk_offset, 0});
    layout.add(c.log_size, c.width);
  }
  // Chunks are separate submissions, so no chunk's table or buffers are replaced while an earlier one
  // still runs.
  upload_array<SortRow>(ctx_, rows_, rows, "bitonic row table");
  rows_sent_ += rows.size();
  run(layout, [](VkCommandBuffer) {}, dev, drop_tail, stats);
}

void BitonicNetwork::sort_windows(const Batch& batch, uint32_t chunk, const DeviceLists& dev, GpuSortStats& stats) {
  const uint32_t log_chunk = static_cast<uint32_t>(std::countr_zero(chunk));
  const uint32_t count = static_cast<uint32_t>(batch.list_count());
  const Room room = this->room(plan_bytes(count, log_chunk + 1));
  // A batch whose list sizes stayed on the device: its whole layout counted there, which one submission
  // holds as a rule (the batch planner left room for a sorter's two copies); else its offsets come to the
  // host for the walk below.
  std::vector<uint32_t> device_offsets;
  if (!batch.lists) {
    const Layout whole = count_layout(count, log_chunk, dev, stats);
    if (room.fits(whole.elements, whole.rows)) {
      if (whole.rows > 0) sort_planned(0, count, log_chunk, whole, dev, stats, true);
      return;
    }
    device_offsets.resize(count + 1);
    download(ctx_, dev.offsets(), 0, device_offsets.data(), device_offsets.size() * sizeof(uint32_t));
  }
  auto size = [&](uint32_t i) {
    return batch.lists ? static_cast<uint32_t>(batch.lists->list_size(batch.list_begin + i)) : device_offsets[i + 1] - device_offsets[i];
  };
  std::vector<BitonicEntry> alone;
  Layout part;
  uint32_t lo = 0;
  auto flush = [&](uint32_t hi) {
    if (part.rows > 0) sort_planned(lo, hi, log_chunk, part, dev, stats, false);
    part = {};
    lo = hi;
  };
  for (uint32_t i = 0; i < count; ++i) {
    const uint32_t n = size(i);
    const Windows w = windows_of(n, log_chunk);
    const uint64_t elements = (uint64_t{w.whole} << log_chunk) + (w.last > 0 ? uint64_t{1} << w.last : 0);
    const uint32_t rows = (w.whole > 0) + (w.last > 0);
    if (!room.fits(elements, rows)) {
      flush(i);
      for (uint32_t c = 0; c < n; c += chunk)
        alone.push_back({static_cast<uint32_t>(std::countr_zero(std::bit_ceil(std::min(chunk, n - c)))), i, 1, c});
      lo = i + 1;
      continue;
    }
    if (!room.fits(part.elements + elements, part.rows + rows)) flush(i);
    if (w.whole > 0) part.add(log_chunk, w.whole);
    if (w.last > 0) part.add(w.last, 1);
  }
  flush(count);
  if (!alone.empty()) sort(std::move(alone), dev, false, stats);
}

BitonicNetwork::Layout BitonicNetwork::count_layout(uint32_t count, uint32_t log_chunk, const DeviceLists& dev, GpuSortStats& stats) {
  const uint32_t fields = log_chunk + 1, blocks = (count + kPlanBlock - 1) / kPlanBlock;
  ensure_plan_buffers(blocks, fields);
  ctx_.run([&](VkCommandBuffer cmd) {
    timer_.reset(cmd);
    timer_.write(cmd, 0);
    record_plan_count(cmd, 0, count, blocks, log_chunk, dev, stats);
    timer_.write(cmd, 1);
  });
  stats.device_seconds += timer_.seconds(0, 1);
  std::vector<uint32_t> found(fields);
  download(ctx_, plan_totals_, 0, found.data(), fields * sizeof(uint32_t));
  // Field L - 1: rows of class L (a row of a list's whole-chunk windows is of class log_chunk); field
  // log_chunk: the whole-chunk windows, the elements of that class's rows.
  Layout layout;
  for (uint32_t cls = log_chunk; cls >= 1; --cls) {
    const uint32_t rows = found[cls - 1];
    if (rows == 0) continue;
    const uint64_t elements = cls == log_chunk ? uint64_t{found[log_chunk]} << log_chunk : uint64_t{rows} << cls;
    if (layout.by_log.size() <= cls) layout.by_log.resize(cls + 1, 0), layout.rows_by_log.resize(cls + 1, 0);
    layout.by_log[cls] = elements, layout.rows_by_log[cls] = rows;
    layout.elements += elements, layout.rows += rows;
  }
  return layout;
}

void BitonicNetwork::ensure_plan_buffers(uint32_t blocks, uint32_t fields) {
  ensure_capacity(ctx_, plan_blocks_, std::max<uint64_t>(1, blocks) * fields * sizeof(uint32_t), "bitonic row plan block sums");
  ensure_capacity(ctx_, plan_totals_, 3 * fields * sizeof(uint32_t), "bitonic row plan totals");
  ensure_capacity(ctx_, rows_, sizeof(SortRow), "bitonic row table");
}

void BitonicNetwork::record_plan_count(VkCommandBuffer cmd, uint32_t list_lo, uint32_t list_hi, uint32_t blocks, uint32_t log_chunk,
                                       const DeviceLists& dev, GpuSortStats& stats) {
  const uint32_t fields = log_chunk + 1;
  const uint64_t offsets = (uint64_t{list_hi - list_lo} + 1) * sizeof(uint32_t), sums = uint64_t{blocks} * fields * sizeof(uint32_t);
  PlanPush p{list_lo, list_hi, blocks, kCount, log_chunk, 0};
  plan_.dispatch(cmd, {&dev.offsets(), &plan_blocks_, &plan_totals_, &rows_}, &p, blocks, {offsets, sums});
  compute_barrier(cmd);
  p.mode = kScan;
  plan_.dispatch(cmd, {&dev.offsets(), &plan_blocks_, &plan_totals_, &rows_}, &p, ComputeKernel::kLocalSize,
                 {sums, sums + 3 * fields * sizeof(uint32_t)});
  compute_barrier(cmd);
  stats.dispatches += 2;
}

void BitonicNetwork::sort_planned(uint32_t list_lo, uint32_t list_hi, uint32_t log_chunk, const Layout& layout, const DeviceLists& dev,
                                  GpuSortStats& stats, bool counted) {
  const uint32_t fields = log_chunk + 1, blocks = (list_hi - list_lo + kPlanBlock - 1) / kPlanBlock;
  ensure_plan_buffers(blocks, fields);
  ensure_capacity(ctx_, rows_, uint64_t{layout.rows} * sizeof(SortRow), "bitonic row table");
  rows_built_ += layout.rows;
  run(
      layout,
      [&](VkCommandBuffer cmd) {
        // The network reads the table in this submission, before the totals can be checked: a row the
        // device did not write is zeros, never an earlier batch's row.
        vkCmdFillBuffer(cmd, rows_.handle(), 0, uint64_t{layout.rows} * sizeof(SortRow), 0);
        compute_barrier(cmd);
        // Counted already (count_layout()): the block prefixes and totals are still in their buffers.
        if (!counted) record_plan_count(cmd, list_lo, list_hi, blocks, log_chunk, dev, stats);
        const uint64_t offsets = (uint64_t{list_hi - list_lo} + 1) * sizeof(uint32_t), sums = uint64_t{blocks} * fields * sizeof(uint32_t);
        const PlanPush p{list_lo, list_hi, blocks, kWrite, log_chunk, layout.rows};
        plan_.dispatch(cmd, {&dev.offsets(), &plan_blocks_, &plan_totals_, &rows_}, &p, blocks,
                       {offsets + sums + 3 * fields * sizeof(uint32_t), uint64_t{layout.rows} * sizeof(SortRow)});
        compute_barrier(cmd);
        ++stats.dispatches;
      },
      dev, false, stats);
  // A layout counted on the device is those very totals: nothing to compare.
  if (counted) return;
  std::vector<uint32_t> found(fields);
  download(ctx_, plan_totals_, 0, found.data(), fields * sizeof(uint32_t));
  for (uint32_t k = 0; k < fields; ++k) {
    const uint32_t cls = k < log_chunk ? k + 1 : log_chunk;
    const uint64_t planned = k < log_chunk ? layout.rows_of(cls) : layout.elements_of(cls) >> cls;
    if (found[k] != planned)
      throw Error("internal: the device's bitonic row plan found " + std::to_string(found[k]) +
                  (k < log_chunk ? " rows of 2^" + std::to_string(cls) : std::string(" whole-chunk windows")) +
                  " where the host counted " + std::to_string(planned));
  }
}

// The plan's block sums and totals for `lists` lists, less what this network holds of them already.
uint64_t BitonicNetwork::plan_bytes(uint32_t lists, uint32_t fields) const {
  const uint64_t want = (uint64_t{(lists + kPlanBlock - 1) / kPlanBlock} + 1 + 3) * fields * sizeof(uint32_t);
  const uint64_t held = plan_blocks_.size() + plan_totals_.size();
  return want > held ? want - held : 0;
}

template <class RecordRows>
void BitonicNetwork::run(const Layout& layout, RecordRows&& record_rows, const DeviceLists& dev, bool drop_tail, GpuSortStats& stats) {
  ++submissions_;
  const uint64_t elements = layout.elements;
  ensure_capacity(ctx_, sort_a_, elements * sizeof(Segment), "bitonic sorting buffer");
  ensure_capacity(ctx_, sort_b_, elements * sizeof(Segment), "bitonic sorting buffer");
  const uint32_t max_log = static_cast<uint32_t>(layout.by_log.empty() ? 0 : layout.by_log.size() - 1);
  largest_ = std::max<uint64_t>(largest_, uint64_t{1} << max_log);
  ctx_.run([&](VkCommandBuffer cmd) {
    timer_.reset(cmd);
    timer_.write(cmd, 0);
    record_rows(cmd);
    const FillPush fp{static_cast<uint32_t>(elements), layout.rows};
    const uint64_t bytes = elements * sizeof(Segment);
    fill_.dispatch(cmd, {&dev.segments(), &dev.offsets(), &rows_, &sort_a_}, &fp, elements, {bytes, bytes});
    compute_barrier(cmd);
    ++stats.dispatches;
    ++stats.passes;
    stats.elements += elements;

    const Buffer* bufs[2] = {&sort_a_, &sort_b_};
    int from = 0;
    for (uint32_t phase = 0; phase < max_log; ++phase) {
      // Entries of exactly 2^(phase+1) are in their last phase; shorter ones are done. Entries lie by
      // decreasing size, so each group is a prefix of the buffer.
      uint64_t active_end = 0, final_begin = 0;
      for (uint32_t l = phase + 1; l < layout.by_log.size(); ++l) {
        active_end += layout.by_log[l];
        if (l > phase + 1) final_begin += layout.by_log[l];
      }
      for (int step = static_cast<int>(phase); step >= 0; --step) {
        const StepPush sp{static_cast<uint32_t>(active_end), static_cast<uint32_t>(final_begin), phase + 1, 1u << step};
        step_.dispatch(cmd, {bufs[from], bufs[1 - from]}, &sp, active_end, {active_end * sizeof(Segment), active_end * sizeof(Segment)});
        compute_barrier(cmd);
        from = 1 - from;
        ++stats.passes;
        ++stats.dispatches;
        stats.elements += active_end;
      }
    }
    const CompactPush cp{static_cast<uint32_t>(elements), layout.rows, drop_tail ? 1u : 0u};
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
