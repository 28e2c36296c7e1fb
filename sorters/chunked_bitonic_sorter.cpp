// The paper's future work (§6): lists of any length. Chunks of at most D are sorted by the bitonic
// network (each list padded to its own power of two rather than its scanline's; its row table built on the
// device from the offsets), then every list longer than D is merged in ⌈log2(n/D)⌉ further passes until it
// is one sorted run.
#include <bit>
#include <chrono>

#include "core/error.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "sorters/bitonic_network.hpp"
#include "core/vulkan/list_plan.hpp"
#include "core/vulkan/run_merger.hpp"

namespace strata {
namespace {

class ChunkedBitonicSorter final : public Sorter {
 public:
  ChunkedBitonicSorter(const ModuleParams& p, VulkanContext& ctx)
      : ctx_(ctx), chunk_(static_cast<uint32_t>(p.integer("chunk"))), network_(ctx), plan_(ctx), merger_(ctx) {
    if (!std::has_single_bit(chunk_))
      throw Error("render.sorter (chunked_bitonic): chunk = " + std::to_string(chunk_) + " must be a power of two");
  }

  Residence residence() const override { return Residence::device; }
  bool exact() const override { return true; }
  // Its windows are laid out from a count on the device where the host has no list sizes.
  bool reads_list_sizes(std::size_t) const override { return false; }
  void begin_frame() override {
    gpu_ = {}, seconds_ = 0.0, long_lists_ = 0;
    rows_built_at_frame_ = network_.rows_built(), rows_sent_at_frame_ = network_.rows_sent();
  }

  void sort(Batch& batch) override {
    const auto start = std::chrono::steady_clock::now();
    network_.sort_windows(batch, chunk_, *batch.device, gpu_);
    // The lists longer than a chunk, found on the device.
    const ListPlanShape shape = plan_.measure(*batch.device, chunk_, chunk_, RunMerger::span_for(chunk_), false, gpu_);
    if (shape.long_lists > 0) {
      ctx_.run([&](VkCommandBuffer cmd) { plan_.record(cmd, *batch.device, shape, gpu_); });
      merger_.merge(plan_, shape, chunk_, *batch.device, gpu_);
    }
    long_lists_ += shape.long_lists;
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  nlohmann::json report() const override {
    nlohmann::json j = {{"seconds", seconds_},
                        {"chunk", chunk_},
                        {"long_lists", long_lists_},
                        {"merge_passes", merger_.passes()},
                        {"rows_built_on_device", network_.rows_built() - rows_built_at_frame_},
                        {"rows_sent_up", network_.rows_sent() - rows_sent_at_frame_}};
    gpu_.add_to(j);
    return j;
  }

 private:
  const VulkanContext& ctx_;
  uint32_t chunk_;
  BitonicNetwork network_;
  ListPlan plan_;
  RunMerger merger_;
  GpuSortStats gpu_;
  double seconds_ = 0.0;
  uint64_t long_lists_ = 0, rows_built_at_frame_ = 0, rows_sent_at_frame_ = 0;
};

[[maybe_unused]] const bool registered = SorterRegistry::instance().add(
    {"chunked_bitonic",
     "lists of any length: bitonic-sorted chunks of at most `chunk`, then merge passes (GPU, exact)",
     {{"chunk", int64_t{4096}, "D: chunk length sorted by the bitonic network (a power of two)", {}, 2.0, double(1 << 24)}},
     [](const ModuleEnv& env) { return std::make_unique<ChunkedBitonicSorter>(env.params, *env.vulkan); },
     true});

}  // namespace
}  // namespace strata
