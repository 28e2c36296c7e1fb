// The paper's baseline (§4.3, after Kipfer et al. 2004): per tile scanline, the scanline's lists go into a
// sorting buffer of S'max × w_tile elements (S'max: the power of two at or above the scanline's longest
// list, at most D = max_list), padded with nulls, sorted by the multi-pass bitonic network, one dispatch
// per (phase, step), ping-ponging between two buffers. Where the paper ran one scanline at a time, each
// pass here covers every scanline of a batch that still has merging to do (bitonic_network.hpp).
#include <algorithm>
#include <bit>
#include <chrono>

#include "core/error.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "sorters/bitonic_network.hpp"

namespace strata {
namespace {

class BitonicSorter final : public Sorter {
 public:
  BitonicSorter(const ModuleParams& p, VulkanContext& ctx)
      : max_list_(static_cast<uint32_t>(p.integer("max_list"))),
        truncate_(p.text("on_overflow") == "truncate"),
        network_(ctx) {
    if (!std::has_single_bit(max_list_))
      throw Error("render.sorter (bitonic): max_list = " + std::to_string(max_list_) +
                  " must be a power of two (the bitonic network sorts power-of-two lengths)");
  }

  Residence residence() const override { return Residence::device; }
  bool exact() const override { return true; }
  // A truncated list keeps its first max_list segments as they arrived.
  bool reads_arrival_order() const override { return truncate_; }
  std::size_t max_list() const override { return max_list_; }
  // A frame with no list past max_list needs only each scanline's longest, which the device counts.
  bool reads_list_sizes(std::size_t longest) const override { return longest > max_list_; }
  void begin_frame() override { stats_ = {}, gpu_ = {}; }

  void sort(Batch& batch) override {
    const auto start = std::chrono::steady_clock::now();
    if (!batch.lists && batch.row_longest.size() != batch.rows.size())
      throw Error("internal: bitonic given a batch with neither its lists nor its scanlines' longest");
    // Each scanline's S'max, and the overflow check, on the host, where list lengths (or, left on the
    // device, each scanline's longest) are known before anything is dispatched.
    std::vector<BitonicEntry> entries;
    for (std::size_t r = 0; r < batch.rows.size(); ++r) {
      const TileRow& row = batch.rows[r];
      std::size_t longest = batch.lists ? 0 : batch.row_longest[r];
      if (longest > max_list_) throw Error("internal: bitonic's scanline longest past max_list without the lists to check them");
      if (batch.lists) {
        const SegmentLists& lists = *batch.lists;
        for (int i = 0; i < row.width; ++i) {
          const std::size_t n = lists.list_size(row.list_begin + i);
          longest = std::max(longest, n);
          if (n <= max_list_) continue;
          ++stats_.overflow_lists;
          stats_.dropped_segments += n - max_list_;
          if (!truncate_) {
            const auto [x, y] = lists.layout.pixel_of(row.list_begin + i);
            throw Error("bitonic: the list of pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") in tile " +
                        std::to_string(row.tile) + " holds " + std::to_string(n) + " segments, more than max_list = " +
                        std::to_string(max_list_) +
                        " (the paper's D); set render.sorter.on_overflow = \"truncate\" to drop the excess, raise "
                        "max_list, or use chunked_bitonic");
          }
        }
      }
      stats_.longest_list = std::max(stats_.longest_list, longest);
      if (longest < 2) continue;
      const uint32_t size = std::min<uint32_t>(std::bit_ceil(static_cast<uint32_t>(longest)), max_list_);
      entries.push_back({static_cast<uint32_t>(std::countr_zero(size)), static_cast<uint32_t>(row.list_begin - batch.list_begin),
                         static_cast<uint32_t>(row.width), 0});
    }
    network_.sort(std::move(entries), *batch.device, truncate_, gpu_);
    stats_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  nlohmann::json report() const override {
    nlohmann::json j = {{"seconds", stats_.seconds},
                        {"longest_list", stats_.longest_list},
                        {"largest_sort_size", network_.largest_sort()},
                        {"overflow_lists", stats_.overflow_lists},
                        {"dropped_segments", stats_.dropped_segments}};
    gpu_.add_to(j);
    return j;
  }

 private:
  struct Stats {
    uint64_t overflow_lists = 0, dropped_segments = 0;
    std::size_t longest_list = 0;
    double seconds = 0.0;
  };

  uint32_t max_list_;
  bool truncate_;
  BitonicNetwork network_;
  Stats stats_;
  GpuSortStats gpu_;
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
