// The k-buffer of HAVS (Callahan et al. 2005): exact when no segment arrives more than k − 1 places out of
// back-to-front order, approximate beyond; its natural partner is visibility-ordered emission from the
// projector. The run reports the inversions it leaves.
#include <chrono>

#include "compute_kernel.hpp"
#include "device_lists.hpp"
#include "gpu_sort_stats.hpp"
#include "sorter.hpp"
#include "timestamp_queries.hpp"
#include "vulkan_context.hpp"

#include "kbuffer_sort.spv.h"

namespace strata {
namespace {

struct Push {
  uint32_t list_count, k;
};

class KBufferSorter final : public Sorter {
 public:
  KBufferSorter(const ModuleParams& p, VulkanContext& ctx)
      : ctx_(ctx), k_(static_cast<uint32_t>(p.integer("k"))), kernel_(ctx, kbuffer_sort_spv, 2, sizeof(Push), "kbuffer_sort"),
        timer_(ctx, 2) {}

  Residence residence() const override { return Residence::device; }
  bool exact() const override { return false; }
  void begin_frame() override { gpu_ = {}, seconds_ = 0.0; }

  void sort(Batch& batch) override {
    const auto start = std::chrono::steady_clock::now();
    const DeviceLists& dev = *batch.device;
    const Push push{dev.list_count(), k_};
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      kernel_.dispatch(cmd, {&dev.segments(), &dev.offsets()}, &push, dev.list_count());
      compute_barrier(cmd);
      timer_.write(cmd, 1);
    });
    gpu_.device_seconds += timer_.seconds(0, 1);
    ++gpu_.dispatches, ++gpu_.passes;
    gpu_.elements += batch.segment_count();
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  nlohmann::json report() const override {
    nlohmann::json j = {{"seconds", seconds_}, {"k", k_}};
    gpu_.add_to(j);
    return j;
  }

 private:
  const VulkanContext& ctx_;
  uint32_t k_;
  ComputeKernel kernel_;
  TimestampQueries timer_;
  GpuSortStats gpu_;
  double seconds_ = 0.0;
};

[[maybe_unused]] const bool registered = SorterRegistry::instance().add(
    {"kbuffer",
     "HAVS k-buffer (GPU): streams each list through k entries, emitting the backmost; approximate",
     {{"k", int64_t{8}, "entries in the buffer; exact when nothing arrives k or more places out of order", {}, 1.0, 64.0}},
     [](const ModuleEnv& env) { return std::make_unique<KBufferSorter>(env.params, *env.vulkan); },
     true});

}  // namespace
}  // namespace strata
