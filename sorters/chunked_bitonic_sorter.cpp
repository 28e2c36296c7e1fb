// The paper's future work (§6): lists of any length. Chunks of at most D are sorted by the bitonic
// network (each list padded to its own power of two rather than its scanline's), then every list longer
// than D is merged in ⌈log2(n/D)⌉ further passes until it is one sorted run.
#include <algorithm>
#include <bit>
#include <chrono>

#include "bitonic_network.hpp"
#include "compute_kernel.hpp"
#include "device_lists.hpp"
#include "error.hpp"
#include "sorter.hpp"
#include "timestamp_queries.hpp"
#include "vulkan_context.hpp"

#include "chunked_merge.spv.h"

namespace strata {
namespace {

struct LongList {
  uint32_t elem_base, first, count;
};
struct MergePush {
  uint32_t total, list_count, run_length, from_scratch;
};

class ChunkedBitonicSorter final : public Sorter {
 public:
  ChunkedBitonicSorter(const ModuleParams& p, VulkanContext& ctx)
      : ctx_(ctx),
        chunk_(static_cast<uint32_t>(p.integer("chunk"))),
        network_(ctx),
        merge_(ctx, chunked_merge_spv, 3, sizeof(MergePush), "chunked_merge"),
        timer_(ctx, 2) {
    if (!std::has_single_bit(chunk_))
      throw Error("render.sorter (chunked_bitonic): chunk = " + std::to_string(chunk_) + " must be a power of two");
  }

  Residence residence() const override { return Residence::device; }
  bool exact() const override { return true; }
  void begin_frame() override { gpu_ = {}, seconds_ = 0.0, long_lists_ = 0, merge_passes_ = 0; }

  void sort(Batch& batch) override {
    const auto start = std::chrono::steady_clock::now();
    const SegmentLists& lists = *batch.lists;
    std::vector<BitonicEntry> entries;
    std::vector<LongList> long_lists;
    uint32_t long_elements = 0;
    uint32_t longest = 0;
    for (std::size_t i = batch.list_begin; i < batch.list_end; ++i) {
      const uint32_t n = static_cast<uint32_t>(lists.list_size(i));
      if (n < 2) continue;
      const uint32_t local = static_cast<uint32_t>(i - batch.list_begin);
      for (uint32_t c = 0; c < n; c += chunk_) {
        const uint32_t size = std::bit_ceil(std::min(chunk_, n - c));
        entries.push_back({static_cast<uint32_t>(std::countr_zero(size)), local, 1, c});
      }
      if (n > chunk_) {
        long_lists.push_back({long_elements, static_cast<uint32_t>(lists.offsets[i] - batch.segment_begin), n});
        long_elements += n;
        longest = std::max(longest, n);
      }
    }
    network_.sort(std::move(entries), *batch.device, false, gpu_);
    if (!long_lists.empty()) merge(long_lists, long_elements, longest, *batch.device);
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  nlohmann::json report() const override {
    nlohmann::json j = {{"seconds", seconds_}, {"chunk", chunk_}, {"long_lists", long_lists_}, {"merge_passes", merge_passes_}};
    gpu_.add_to(j);
    return j;
  }

 private:
  void merge(const std::vector<LongList>& long_lists, uint32_t elements, uint32_t longest, const DeviceLists& dev) {
    ensure_capacity(ctx_, table_, long_lists.size() * sizeof(LongList), "long-list table");
    std::copy(long_lists.begin(), long_lists.end(), table_.as<LongList>());
    ensure_capacity(ctx_, scratch_, uint64_t{elements} * sizeof(Segment), "merge scratch buffer");
    long_lists_ += long_lists.size();
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      uint32_t from_scratch = 0;
      for (uint64_t run = chunk_; run < longest; run *= 2) {
        const MergePush push{elements, static_cast<uint32_t>(long_lists.size()), static_cast<uint32_t>(run), from_scratch};
        merge_.dispatch(cmd, {&dev.segments(), &scratch_, &table_}, &push, elements);
        compute_barrier(cmd);
        from_scratch ^= 1u;
        ++merge_passes_, ++gpu_.passes, ++gpu_.dispatches;
        gpu_.elements += elements;
      }
      // An odd number of merges leaves the lists in scratch: one more pass with a run longer than any
      // list is a plain copy back.
      if (from_scratch) {
        const MergePush push{elements, static_cast<uint32_t>(long_lists.size()), UINT32_MAX / 2 + 1, 1};
        merge_.dispatch(cmd, {&dev.segments(), &scratch_, &table_}, &push, elements);
        compute_barrier(cmd);
        ++gpu_.passes, ++gpu_.dispatches;
        gpu_.elements += elements;
      }
      timer_.write(cmd, 1);
    });
    gpu_.device_seconds += timer_.seconds(0, 1);
  }

  const VulkanContext& ctx_;
  uint32_t chunk_;
  BitonicNetwork network_;
  ComputeKernel merge_;
  TimestampQueries timer_;
  Buffer table_, scratch_;
  GpuSortStats gpu_;
  double seconds_ = 0.0;
  uint64_t long_lists_ = 0, merge_passes_ = 0;
};

[[maybe_unused]] const bool registered = SorterRegistry::instance().add(
    {"chunked_bitonic",
     "lists of any length: bitonic-sorted chunks of at most `chunk`, then merge passes (GPU, exact)",
     {{"chunk", int64_t{4096}, "D: chunk length sorted by the bitonic network (a power of two)", {}, 2.0, double(1 << 24)}},
     [](const ModuleEnv& env) { return std::make_unique<ChunkedBitonicSorter>(env.params, *env.vulkan); },
     true});

}  // namespace
}  // namespace strata
