// The k-buffer of HAVS (Callahan et al. 2005), with HAVS's k: k segments held besides the incoming one;
// each arrival, once k are held, is compared with them and the backmost of the k + 1 is emitted (so k = 1
// already swaps adjacent pairs), the held ones flushed backmost first at the end of the list. Exact when
// no segment arrives more than k places after its place in visibility order, approximate beyond; its
// natural partner is visibility-ordered emission from the projector. The run reports the inversions it
// leaves.
#include <algorithm>
#include <chrono>

#include "core/error.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "core/vulkan/gpu_sort_stats.hpp"

#include "kbuffer_sort.spv.h"

namespace strata {
namespace {

struct Push {
  uint32_t count, k, window, mode, window_begin;
};

constexpr uint32_t kMaxK = 64;  // kbuffer_sort.comp's kMaxK

// The shader's State record: first, count, size, out_pos, then the (at most k) held entries.
struct State {
  uint32_t first, count, size, out_pos;
  float buf[kMaxK][4];
};

class KBufferSorter final : public Sorter {
 public:
  KBufferSorter(const ModuleParams& p, VulkanContext& ctx)
      : ctx_(ctx), k_(static_cast<uint32_t>(p.integer("k"))), kernel_(ctx, kbuffer_sort_spv, 3, sizeof(Push), "kbuffer_sort"),
        timer_(ctx, 2) {
    // One streamed segment costs up to k + 2 loop steps (k insertion shifts past the held entries, the
    // insertion loop's exit, the segment loop's step); copying the state in and out and the final flush
    // cost up to 3 (kMaxK + 1) more, with the loops' exits. Devices without a loop limit get a window
    // longer than any list.
    const uint64_t budget = std::min<uint64_t>(ctx.loop_budget(), UINT32_MAX);
    const uint64_t fixed = 3 * (kMaxK + 1) + 8;
    if (budget <= fixed + (k_ + 2))
      throw Error("render.sorter (kbuffer): this device's loop budget (" + std::to_string(budget) + ") is too small for k = " +
                  std::to_string(k_));
    window_ = static_cast<uint32_t>((budget - fixed) / (k_ + 2));
  }

  Residence residence() const override { return Residence::device; }
  bool exact() const override { return false; }
  // Only the lists longer than a window are looked for on the host.
  bool reads_list_sizes(std::size_t longest) const override { return longest > window_; }
  void begin_frame() override { gpu_ = {}, seconds_ = 0.0, windowed_ = 0; }

  void sort(Batch& batch) override {
    const auto start = std::chrono::steady_clock::now();
    const DeviceLists& dev = *batch.device;
    std::vector<State> longs;
    uint32_t longest = 0;
    // A batch known to hold no list past the window is not walked: its host lists may not be there.
    if (batch.longest_list > window_) {
      const SegmentLists& lists = *batch.lists;
      for (std::size_t i = batch.list_begin; i < batch.list_end; ++i) {
        const uint32_t n = static_cast<uint32_t>(lists.list_size(i));
        if (n <= window_) continue;
        const uint32_t first = static_cast<uint32_t>(lists.offsets[i] - batch.segment_begin);
        longs.push_back({first, n, 0, first, {}});
        longest = std::max(longest, n);
      }
    }
    windowed_ += longs.size();
    upload_array<State>(ctx_, states_, longs, "k-buffer state");
    // Bytes each dispatch reads and writes: the lists that fit a window, then the long ones window by window.
    uint64_t in_long = 0;
    for (const State& s : longs) in_long += s.count;
    auto in_window = [&](uint32_t w) {
      uint64_t n = 0;
      for (const State& s : longs) n += s.count > w ? std::min(s.count - w, window_) : 0;
      return Traffic{n * sizeof(Segment), n * sizeof(Segment)};
    };
    const uint64_t fitting = (batch.segment_count() - in_long) * sizeof(Segment);
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      const Push push{dev.list_count(), k_, window_, 0, 0};
      kernel_.dispatch(cmd, {&dev.segments(), &dev.offsets(), &states_}, &push, dev.list_count(), {fitting, fitting});
      compute_barrier(cmd);
      ++gpu_.dispatches;
      for (uint32_t w = 0; w < longest; w += window_) {
        const Push wp{static_cast<uint32_t>(longs.size()), k_, window_, 1, w};
        kernel_.dispatch(cmd, {&dev.segments(), &dev.offsets(), &states_}, &wp, longs.size(), in_window(w));
        compute_barrier(cmd);
        ++gpu_.dispatches;
      }
      timer_.write(cmd, 1);
    });
    gpu_.device_seconds += timer_.seconds(0, 1);
    ++gpu_.passes;
    gpu_.elements += batch.segment_count();
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  nlohmann::json report() const override {
    nlohmann::json j = {{"seconds", seconds_}, {"k", k_}, {"window", window_}, {"windowed_lists", windowed_}};
    gpu_.add_to(j);
    return j;
  }

 private:
  const VulkanContext& ctx_;
  uint32_t k_, window_;
  ComputeKernel kernel_;
  TimestampQueries timer_;
  Buffer states_;
  GpuSortStats gpu_;
  double seconds_ = 0.0;
  uint64_t windowed_ = 0;
};

[[maybe_unused]] const bool registered = SorterRegistry::instance().add(
    {"kbuffer",
     "HAVS k-buffer (GPU): k segments held besides the incoming one, which is compared with them; the backmost of "
     "the k + 1 is emitted (k = 1 already swaps adjacent pairs), the held ones flushed at the list's end; approximate",
     {{"k", int64_t{8},
       "entries held besides the incoming segment (HAVS's k; the backmost of k + 1 leaves); exact when no segment "
       "arrives more than k places after its place in visibility order",
       {}, 1.0, double(kMaxK)}},
     [](const ModuleEnv& env) { return std::make_unique<KBufferSorter>(env.params, *env.vulkan); },
     true});

}  // namespace
}  // namespace strata
