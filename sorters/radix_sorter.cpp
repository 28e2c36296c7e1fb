// LSD radix sort on the depth key, per list (one invocation each, 4-bit digits). key_bits = 32 is exact;
// 24 or 16 bits mean fewer passes over the data but quantised depths: segments closer than the key
// quantum keep their incoming order, and the run reports the inversions that leaves.
#include <chrono>

#include "compute_kernel.hpp"
#include "device_lists.hpp"
#include "error.hpp"
#include "gpu_sort_stats.hpp"
#include "sorter.hpp"
#include "timestamp_queries.hpp"
#include "vulkan_context.hpp"

#include "radix_sort.spv.h"

namespace strata {
namespace {

struct Push {
  uint32_t list_count, key_bits;
};

class RadixSorter final : public Sorter {
 public:
  RadixSorter(const ModuleParams& p, VulkanContext& ctx)
      : ctx_(ctx),
        key_bits_(static_cast<uint32_t>(p.integer("key_bits"))),
        kernel_(ctx, radix_sort_spv, 3, sizeof(Push), "radix_sort"),
        timer_(ctx, 2) {
    if (key_bits_ % 4 != 0)
      throw Error("render.sorter (radix): key_bits = " + std::to_string(key_bits_) + " must be a multiple of 4 (4-bit digits)");
  }

  Residence residence() const override { return Residence::device; }
  bool exact() const override { return key_bits_ == 32; }
  void begin_frame() override { gpu_ = {}, seconds_ = 0.0; }

  void sort(Batch& batch) override {
    const auto start = std::chrono::steady_clock::now();
    const DeviceLists& dev = *batch.device;
    ensure_capacity(ctx_, scratch_, uint64_t{dev.segment_count()} * sizeof(Segment), "radix scratch buffer");
    const Push push{dev.list_count(), key_bits_};
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      kernel_.dispatch(cmd, {&dev.segments(), &scratch_, &dev.offsets()}, &push, dev.list_count());
      compute_barrier(cmd);
      timer_.write(cmd, 1);
    });
    gpu_.device_seconds += timer_.seconds(0, 1);
    ++gpu_.dispatches;
    // Each digit pass reads the list twice (count, scatter); the tie fix-up reads it once more.
    const uint64_t passes = key_bits_ / 4;
    gpu_.passes += passes;
    gpu_.elements += batch.segment_count() * (2 * passes + (key_bits_ == 32 ? 1 : 0));
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  nlohmann::json report() const override {
    nlohmann::json j = {{"seconds", seconds_}, {"key_bits", key_bits_}};
    gpu_.add_to(j);
    return j;
  }

 private:
  const VulkanContext& ctx_;
  uint32_t key_bits_;
  ComputeKernel kernel_;
  TimestampQueries timer_;
  Buffer scratch_;
  GpuSortStats gpu_;
  double seconds_ = 0.0;
};

[[maybe_unused]] const bool registered = SorterRegistry::instance().add(
    {"radix",
     "LSD radix sort of each list on its depth key (GPU); exact with 32 key bits, approximate with fewer",
     {{"key_bits", int64_t{32}, "depth-key bits sorted (multiple of 4): 32 exact, 24 or 16 faster but approximate", {}, 4.0, 32.0}},
     [](const ModuleEnv& env) { return std::make_unique<RadixSorter>(env.params, *env.vulkan); },
     true});

}  // namespace
}  // namespace strata
