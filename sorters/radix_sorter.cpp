// A cooperative LSD radix sort on the depth key (GPU, radix_sort.comp): consecutive short lists packed
// into tiles of at most `chunk` segments, one workgroup a tile, each pass a workgroup-wide counting sort
// in shared memory; longer lists in chunks that are then merged (run_merger.hpp). key_bits = 32 is exact
// (tiles with equal depths in a list are sorted again by the whole visibility order); 24 or 16 bits
// mean fewer passes but quantised depths: segments closer than the key quantum keep their incoming
// order, and the run reports the inversions that leaves.
#include <chrono>

#include "core/error.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "core/vulkan/gpu_sort_stats.hpp"
#include "core/vulkan/list_plan.hpp"
#include "core/vulkan/run_merger.hpp"

#include "radix_sort.spv.h"

namespace strata {
namespace {

struct Push {
  uint32_t tile_count, key_bits;
};

constexpr uint32_t kTile = 512;      // radix_sort.comp's kTile
// A tile packs at most 256 lists (two 4-bit passes on the list index): ListPlan's blocks.
static_assert(ListPlan::kBlock <= 256);

class RadixSorter final : public Sorter {
 public:
  RadixSorter(const ModuleParams& p, VulkanContext& ctx)
      : ctx_(ctx),
        key_bits_(static_cast<uint32_t>(p.integer("key_bits"))),
        chunk_(static_cast<uint32_t>(p.integer("chunk"))),
        kernel_(ctx, radix_sort_spv, 4, sizeof(Push), "radix_sort"),
        plan_(ctx),
        merger_(ctx),
        timer_(ctx, 2) {
    if (key_bits_ % 4 != 0)
      throw Error("render.sorter (radix): key_bits = " + std::to_string(key_bits_) + " must be a multiple of 4 (4-bit digits)");
    if (chunk_ > kTile)
      throw Error("render.sorter (radix): chunk = " + std::to_string(chunk_) + " is more than a tile holds (" + std::to_string(kTile) +
                  " segments in shared memory)");
  }

  Residence residence() const override { return Residence::device; }
  bool exact() const override { return key_bits_ == 32; }
  // Its tables are measured and built on the device (ListPlan).
  bool reads_list_sizes(std::size_t) const override { return false; }
  void begin_frame() override { gpu_ = {}, seconds_ = 0.0; }

  void sort(Batch& batch) override {
    const auto start = std::chrono::steady_clock::now();
    const DeviceLists& dev = *batch.device;
    // Tiles: runs of whole consecutive lists of at most `chunk` segments, or one chunk of a longer list
    // (merged afterwards), the table built on the device from the lists' offsets.
    const ListPlanShape shape = plan_.measure(dev, chunk_, chunk_, RunMerger::span_for(chunk_), true, gpu_);
    ensure_capacity(ctx_, scratch_, uint64_t{dev.segment_count()} * sizeof(Segment), "radix scratch buffer");
    const uint64_t passes = key_bits_ / 4 + 2;
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      plan_.record(cmd, dev, shape, gpu_);
      const Push push{shape.tile_count(), key_bits_};
      // Every segment is read and written twice (into shared memory and out through scratch); the passes
      // themselves run in shared memory.
      const uint64_t bytes = uint64_t{dev.segment_count()} * sizeof(Segment) * 2;
      kernel_.dispatch(cmd, {&dev.segments(), &scratch_, &dev.offsets(), &plan_.tile_table()}, &push,
                       uint64_t{push.tile_count} * ComputeKernel::kLocalSize, {bytes, bytes});
      compute_barrier(cmd);
      timer_.write(cmd, 1);
    });
    gpu_.device_seconds += timer_.seconds(0, 1);
    ++gpu_.dispatches;
    gpu_.passes += passes;
    gpu_.elements += batch.segment_count() * passes;
    merger_.merge(plan_, shape, chunk_, dev, gpu_, key_bits_);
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
  ListPlan plan_;
  RunMerger merger_;
  TimestampQueries timer_;
  Buffer scratch_;
  GpuSortStats gpu_;
  double seconds_ = 0.0;
};

[[maybe_unused]] const bool registered = SorterRegistry::instance().add(
    {"radix",
     "cooperative LSD radix sort on the depth key (GPU): short lists packed into tiles, one workgroup a tile, "
     "each pass a workgroup counting sort in shared memory; long lists in chunks, then merged; exact with 32 key bits",
     {{"key_bits", int64_t{32}, "depth-key bits sorted (multiple of 4): 32 exact, 24 or 16 faster but approximate", {}, 4.0, 32.0},
      {"chunk", int64_t{512}, "most segments a tile holds (at most 512); longer lists are sorted in chunks of this and merged",
       {}, 2.0, 512.0}},
     [](const ModuleEnv& env) { return std::make_unique<RadixSorter>(env.params, *env.vulkan); },
     true});

}  // namespace
}  // namespace strata
