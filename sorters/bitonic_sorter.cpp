// The paper's baseline (§4.3, after Kipfer et al. 2004): per tile scanline, the scanline's lists go into a
// sorting buffer of S'max × w_tile elements (S'max: the power of two at or above the scanline's longest
// list, at most D = max_list), padded with nulls, and are sorted by the multi-pass bitonic network, one
// dispatch per (phase, step), ping-ponging between two buffers. Where the paper ran one scanline at a
// time, each pass here covers every scanline of a batch that still has merging to do: scanlines are laid
// out by decreasing S'max, so those still active are a prefix of the buffer.
#include <algorithm>
#include <bit>
#include <chrono>

#include "compute_kernel.hpp"
#include "device_lists.hpp"
#include "error.hpp"
#include "sorter.hpp"
#include "timestamp_queries.hpp"
#include "vulkan_buffer.hpp"
#include "vulkan_context.hpp"

#include "bitonic_compact.spv.h"
#include "bitonic_fill.spv.h"
#include "bitonic_step.spv.h"

namespace strata {
namespace {

struct SortRow {
  uint32_t base, log_size, list_begin, width;
};

struct FillPush {
  uint32_t total, row_count;
};
struct StepPush {
  uint32_t active_end, final_begin, phase_shift, partner_bit;
};

class BitonicSorter final : public Sorter {
 public:
  BitonicSorter(const ModuleParams& p, VulkanContext& ctx)
      : ctx_(ctx),
        max_list_(static_cast<uint32_t>(p.integer("max_list"))),
        truncate_(p.text("on_overflow") == "truncate"),
        fill_(ctx, bitonic_fill_spv, 4, sizeof(FillPush), "bitonic_fill"),
        step_(ctx, bitonic_step_spv, 2, sizeof(StepPush), "bitonic_step"),
        compact_(ctx, bitonic_compact_spv, 5, sizeof(FillPush), "bitonic_compact"),
        timer_(ctx, 2) {
    if (!std::has_single_bit(max_list_))
      throw Error("render.sorter (bitonic): max_list = " + std::to_string(max_list_) +
                  " must be a power of two (the bitonic network sorts power-of-two lengths)");
  }

  Residence residence() const override { return Residence::device; }

  void begin_frame() override { stats_ = {}; }

  void sort(Batch& batch) override {
    const auto start = std::chrono::steady_clock::now();
    const SegmentLists& lists = *batch.lists;
    // Scanlines with something to sort, their S'max, and the overflow check (on the host, where the
    // list lengths are known before anything is dispatched).
    struct Pending {
      uint32_t log_size, list_begin, width;
    };
    std::vector<Pending> pending;
    for (const TileRow& row : batch.rows) {
      std::size_t longest = 0;
      for (int i = 0; i < row.width; ++i) {
        const std::size_t n = lists.list_size(row.list_begin + i);
        longest = std::max(longest, n);
        if (n > max_list_) {
          ++stats_.overflow_lists;
          stats_.dropped_segments += n - max_list_;
          if (!truncate_) {
            const auto [x, y] = lists.layout.pixel_of(row.list_begin + i);
            throw Error("bitonic: the list of pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") in tile " +
                        std::to_string(row.tile) + " holds " + std::to_string(n) + " segments, more than max_list = " +
                        std::to_string(max_list_) +
                        " (the paper's D); set render.sorter.on_overflow = \"truncate\" to drop the excess, or "
                        "raise max_list");
          }
        }
      }
      stats_.longest_list = std::max(stats_.longest_list, longest);
      if (longest < 2) continue;
      const uint32_t size = std::min<uint32_t>(std::bit_ceil(static_cast<uint32_t>(longest)), max_list_);
      pending.push_back({static_cast<uint32_t>(std::countr_zero(size)), static_cast<uint32_t>(row.list_begin - batch.list_begin),
                         static_cast<uint32_t>(row.width)});
    }
    if (pending.empty()) return;

    // Scanlines are gathered into chunks whose sorting buffer fits one storage-buffer binding; each
    // chunk is one submission, since chunks share the row table and sorting buffers.
    const uint64_t capacity = ctx_.limits().maxStorageBufferRange / sizeof(Segment);
    std::size_t next = 0;
    while (next < pending.size()) {
      uint64_t elements = 0;
      std::size_t end = next;
      while (end < pending.size()) {
        const uint64_t e = uint64_t{pending[end].width} << pending[end].log_size;
        if (e > capacity)
          throw Error("bitonic: one scanline needs " + std::to_string(e) + " sorting elements, more than a " +
                      "storage buffer can hold on this device; use more tiles (render.tiles)");
        if (elements + e > capacity) break;
        elements += e;
        ++end;
      }
      sort_chunk(std::vector<Pending>(pending.begin() + next, pending.begin() + end), elements, *batch.device);
      next = end;
    }
    stats_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  nlohmann::json report() const override {
    return {{"passes", stats_.passes},
            {"dispatches", stats_.dispatches},
            {"device_seconds", stats_.device_seconds},
            {"seconds", stats_.seconds},
            {"sorted_elements", stats_.elements},
            {"longest_list", stats_.longest_list},
            {"largest_sort_size", stats_.largest},
            {"overflow_lists", stats_.overflow_lists},
            {"dropped_segments", stats_.dropped_segments},
            {"max_list", max_list_},
            {"on_overflow", truncate_ ? "truncate" : "error"}};
  }

 private:
  template <class Pending>
  void sort_chunk(std::vector<Pending> chunk, uint64_t elements, const DeviceLists& dev) {
    std::stable_sort(chunk.begin(), chunk.end(), [](const auto& a, const auto& b) { return a.log_size > b.log_size; });
    std::vector<SortRow> rows;
    uint32_t base = 0;
    for (const auto& p : chunk) {
      rows.push_back({base, p.log_size, p.list_begin, p.width});
      base += p.width << p.log_size;
    }
    ensure_capacity(ctx_, rows_, rows.size() * sizeof(SortRow), "bitonic row table");
    std::copy(rows.begin(), rows.end(), rows_.as<SortRow>());
    ensure_capacity(ctx_, sort_a_, elements * sizeof(Segment), "bitonic sorting buffer");
    ensure_capacity(ctx_, sort_b_, elements * sizeof(Segment), "bitonic sorting buffer");
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      record_chunk(cmd, rows, elements, dev);
      timer_.write(cmd, 1);
    });
    stats_.device_seconds += timer_.seconds(0, 1);
  }

  void record_chunk(VkCommandBuffer cmd, const std::vector<SortRow>& rows, uint64_t elements, const DeviceLists& dev) {
    const FillPush fp{static_cast<uint32_t>(elements), static_cast<uint32_t>(rows.size())};
    fill_.dispatch(cmd, {&dev.segments(), &dev.offsets(), &rows_, &sort_a_}, &fp, elements);
    compute_barrier(cmd);
    ++stats_.dispatches;

    const uint32_t max_log = rows.front().log_size;
    stats_.largest = std::max<uint64_t>(stats_.largest, uint64_t{1} << max_log);
    const Buffer* bufs[2] = {&sort_a_, &sort_b_};
    int from = 0;
    for (uint32_t phase = 0; phase < max_log; ++phase) {
      // Rows of exactly 2^(phase+1) are in their last phase; shorter ones are done.
      uint32_t active_end = 0, final_begin = 0;
      for (const auto& r : rows) {
        const uint32_t end = r.base + (r.width << r.log_size);
        if (r.log_size > phase + 1) final_begin = end;
        if (r.log_size >= phase + 1) active_end = end;
      }
      for (int step = static_cast<int>(phase); step >= 0; --step) {
        const StepPush sp{active_end, final_begin, phase + 1, 1u << step};
        step_.dispatch(cmd, {bufs[from], bufs[1 - from]}, &sp, active_end);
        compute_barrier(cmd);
        from = 1 - from;
        ++stats_.passes;
        ++stats_.dispatches;
        stats_.elements += active_end;
      }
    }
    compact_.dispatch(cmd, {&sort_a_, &sort_b_, &rows_, &dev.offsets(), &dev.segments()}, &fp, elements);
    compute_barrier(cmd);
    ++stats_.dispatches;
  }

  struct Stats {
    uint64_t passes = 0, dispatches = 0, elements = 0, largest = 0, overflow_lists = 0, dropped_segments = 0;
    std::size_t longest_list = 0;
    double device_seconds = 0.0, seconds = 0.0;
  };

  VulkanContext& ctx_;
  uint32_t max_list_;
  bool truncate_;
  ComputeKernel fill_, step_, compact_;
  TimestampQueries timer_;
  Buffer rows_, sort_a_, sort_b_;
  Stats stats_;
};

[[maybe_unused]] const bool registered = SorterRegistry::instance().add(
    {"bitonic",
     "the paper's GPU baseline: per-scanline multi-pass bitonic network (Kipfer et al.), lists up to max_list",
     {{"max_list", int64_t{4096}, "D: longest list it can sort (a power of two; the paper's texture limit)", {}, 2.0,
       double(1 << 24)},
      {"on_overflow", std::string("error"), "a list longer than max_list: stop with an error, or keep its first max_list segments",
       {"error", "truncate"}}},
     [](const ModuleEnv& env) { return std::make_unique<BitonicSorter>(env.params, *env.vulkan); },
     true});

}  // namespace
}  // namespace strata
