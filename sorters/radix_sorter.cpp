// LSD radix sort on the depth key (GPU): lists of up to `chunk` segments are sorted one per invocation,
// longer ones in chunks that are then merged (run_merger.hpp). key_bits = 32 is exact; 24 or 16 bits
// mean fewer passes but quantised depths: segments closer than the key quantum keep their incoming
// order, and the run reports the inversions that leaves.
#include <chrono>

#include <glm/vec2.hpp>

#include "core/error.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "sorters/gpu_sort_stats.hpp"
#include "sorters/run_merger.hpp"

#include "radix_sort.spv.h"

namespace strata {
namespace {

struct Push {
  uint32_t count, key_bits, chunk, mode;
};

class RadixSorter final : public Sorter {
 public:
  RadixSorter(const ModuleParams& p, VulkanContext& ctx)
      : ctx_(ctx),
        key_bits_(static_cast<uint32_t>(p.integer("key_bits"))),
        chunk_(static_cast<uint32_t>(p.integer("chunk"))),
        kernel_(ctx, radix_sort_spv, 4, sizeof(Push), "radix_sort"),
        merger_(ctx),
        timer_(ctx, 2) {
    if (key_bits_ % 4 != 0)
      throw Error("render.sorter (radix): key_bits = " + std::to_string(key_bits_) + " must be a multiple of 4 (4-bit digits)");
    // The worst run: 8 depth passes, a tie scan, 32 more passes and the copy back, each pass 2n + 36
    // steps with its loops' exits.
    const uint64_t worst = 40ull * (2ull * chunk_ + 36) + 2ull * chunk_ + 64;
    if (worst > ctx.loop_budget())
      throw Error("render.sorter (radix): chunk = " + std::to_string(chunk_) + " needs up to " + std::to_string(worst) +
                  " loop iterations per invocation, more than this device's budget (" +
                  std::to_string(ctx.loop_budget()) + "); use a smaller chunk");
  }

  Residence residence() const override { return Residence::device; }
  bool exact() const override { return key_bits_ == 32; }
  void begin_frame() override { gpu_ = {}, seconds_ = 0.0; }

  void sort(Batch& batch) override {
    const auto start = std::chrono::steady_clock::now();
    const DeviceLists& dev = *batch.device;
    const SegmentLists& lists = *batch.lists;
    std::vector<glm::uvec2> chunks;
    std::vector<uint32_t> counts, firsts;
    for (std::size_t i = batch.list_begin; i < batch.list_end; ++i) {
      const uint32_t n = static_cast<uint32_t>(lists.list_size(i));
      if (n <= chunk_) continue;
      const uint32_t first = static_cast<uint32_t>(lists.offsets[i] - batch.segment_begin);
      for (uint32_t c = 0; c < n; c += chunk_) chunks.emplace_back(first + c, std::min(chunk_, n - c));
      counts.push_back(n);
      firsts.push_back(first);
    }
    ensure_capacity(ctx_, scratch_, uint64_t{dev.segment_count()} * sizeof(Segment), "radix scratch buffer");
    upload_array<glm::uvec2>(ctx_, chunk_table_, chunks, "radix chunk table");
    // Each digit pass reads a run twice (count, scatter) and writes it once.
    const uint64_t passes = key_bits_ / 4;
    uint64_t in_chunks = 0;
    for (const auto& c : chunks) in_chunks += c.y;
    auto traffic = [&](uint64_t segments) { return Traffic{segments * sizeof(Segment) * 2 * passes, segments * sizeof(Segment) * passes}; };
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      const Push lists_push{dev.list_count(), key_bits_, chunk_, 0};
      kernel_.dispatch(cmd, {&dev.segments(), &scratch_, &dev.offsets(), &chunk_table_}, &lists_push, dev.list_count(),
                       traffic(dev.segment_count() - in_chunks));
      compute_barrier(cmd);
      if (!chunks.empty()) {
        const Push chunk_push{static_cast<uint32_t>(chunks.size()), key_bits_, chunk_, 1};
        kernel_.dispatch(cmd, {&dev.segments(), &scratch_, &dev.offsets(), &chunk_table_}, &chunk_push, chunks.size(),
                         traffic(in_chunks));
        compute_barrier(cmd);
        ++gpu_.dispatches;
      }
      timer_.write(cmd, 1);
    });
    gpu_.device_seconds += timer_.seconds(0, 1);
    ++gpu_.dispatches;
    gpu_.passes += passes;
    gpu_.elements += batch.segment_count() * 2 * passes;
    merger_.merge(counts, firsts, chunk_, dev, gpu_, key_bits_);
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  nlohmann::json report() const override {
    nlohmann::json j = {{"seconds", seconds_}, {"key_bits", key_bits_}, {"chunk", chunk_}, {"merge_passes", merger_.passes()}};
    gpu_.add_to(j);
    return j;
  }

 private:
  const VulkanContext& ctx_;
  uint32_t key_bits_, chunk_;
  ComputeKernel kernel_;
  RunMerger merger_;
  TimestampQueries timer_;
  Buffer scratch_, chunk_table_;
  GpuSortStats gpu_;
  double seconds_ = 0.0;
};

[[maybe_unused]] const bool registered = SorterRegistry::instance().add(
    {"radix",
     "LSD radix sort on the depth key (GPU), per list or per chunk then merged; exact with 32 key bits",
     {{"key_bits", int64_t{32}, "depth-key bits sorted (multiple of 4): 32 exact, 24 or 16 faster but approximate", {}, 4.0, 32.0},
      {"chunk", int64_t{256}, "longest run one invocation sorts; longer lists are sorted in chunks and merged", {}, 2.0,
       double(1 << 20)}},
     [](const ModuleEnv& env) { return std::make_unique<RadixSorter>(env.params, *env.vulkan); },
     true});

}  // namespace
}  // namespace strata
