// On the device, lists binned by length class, each class sorted by the method that suits it (after
// CUB's DeviceSegmentedSort and bb_segsort): per-list insertion sort for short lists, a bitonic network
// per list up to `medium`, bitonic chunks plus merge passes beyond. Whether the device or the host sorts
// is measured when the sorter is made, on synthetic lists, and the faster placement kept (on lavapipe,
// the same CPU plus overhead, the host wins). On the host there are no classes: it is the `cpu` sorter's
// list sort (which already picks insertion or radix per list by its length and order) with its
// thresholds measured on the first batch's real lists. Exact either way.
#include <algorithm>
#include <bit>
#include <chrono>
#include <optional>
#include <random>

#include "core/cpu_list_sort.hpp"
#include "core/error.hpp"
#include "core/parallel_for.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "sorters/bitonic_network.hpp"
#include "sorters/run_merger.hpp"

#include "insertion_sort.spv.h"

namespace strata {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct InsertionPush {
  uint32_t list_count, longest;
};

class BucketedSorter final : public Sorter {
 public:
  BucketedSorter(const ModuleParams& p, VulkanContext* ctx)
      : ctx_(ctx),
        small_(static_cast<uint32_t>(p.integer("small"))),
        medium_(static_cast<uint32_t>(p.integer("medium"))),
        threads_(static_cast<int>(p.integer("threads"))),
        placement_(p.text("placement")) {
    if (!std::has_single_bit(medium_) || medium_ < 2)
      throw Error("render.sorter (bucketed): medium = " + std::to_string(medium_) + " must be a power of two");
    if (ctx_) {
      insertion_ = std::make_unique<ComputeKernel>(*ctx_, insertion_sort_spv, 2, sizeof(InsertionPush), "insertion_sort");
      network_ = std::make_unique<BitonicNetwork>(*ctx_);
      merger_ = std::make_unique<RunMerger>(*ctx_);
      timer_ = std::make_unique<TimestampQueries>(*ctx_, 2);
      // Short lists stay within the loop budget: n² / 2 steps.
      const uint64_t budget = ctx_->loop_budget();
      if (uint64_t{small_} * small_ / 2 + 2 * small_ > budget)
        throw Error("render.sorter (bucketed): small = " + std::to_string(small_) + " is too long for this device's loop budget");
    }
    if (placement_ == "device" && !ctx_) throw Error("render.sorter (bucketed): placement = \"device\" needs a Vulkan device");
    if (placement_ == "auto") placement_ = ctx_ ? measure_placement() : "host";
  }

  Residence residence() const override { return placement_ == "device" ? Residence::device : Residence::host; }
  bool exact() const override { return true; }
  void begin_frame() override { gpu_ = {}, seconds_ = 0.0, classes_ = {}; }

  void sort(Batch& batch) override {
    const auto start = Clock::now();
    if (placement_ == "device") sort_on_device(batch);
    else sort_on_host(batch);
    seconds_ += since(start);
  }

  nlohmann::json report() const override {
    nlohmann::json j = {{"seconds", seconds_}, {"placement", placement_}, {"placement_measured_s", measured_}};
    if (placement_ == "device") {
      j["lists_per_class"] = {{"small", classes_[0]}, {"medium", classes_[1]}, {"large", classes_[2]}};
    } else {
      j["host_method"] = "the cpu sorter's list sort, thresholds measured";
      j["insertion_limit"] = how_ ? int64_t(how_->insertion_limit) : -1;
      j["shift_budget"] = how_ ? int64_t(how_->shift_budget) : -1;
    }
    gpu_.add_to(j);
    return j;
  }

 private:
  void sort_on_host(Batch& batch) {
    SegmentLists& lists = *batch.lists;
    if (!how_) how_ = measure_list_sort(batch);
    parallel_for(batch.list_count(), threads_, 256, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = batch.list_begin + b; i < batch.list_begin + e; ++i) sort_list_cpu(lists.list(i), *how_);
    });
  }

  // Among insertion-sort limits and shift budgets, the fastest on a sample of this batch's own lists
  // (copies): lists spread over the whole batch, as the order in which segments arrive differs from one
  // part of the image (and one part of the mesh) to another.
  ListSortChoice measure_list_sort(const Batch& batch) {
    const SegmentLists& lists = *batch.lists;
    const std::size_t stride = std::max<std::size_t>(1, batch.segment_count() / 200000);
    std::vector<Segment> sample;
    std::vector<std::size_t> starts{0};
    for (std::size_t i = batch.list_begin; i < batch.list_end; i += stride) {
      const auto l = lists.list(i);
      sample.insert(sample.end(), l.begin(), l.end());
      starts.push_back(sample.size());
    }
    ListSortChoice best;
    double best_time = INFINITY;
    std::vector<Segment> copy;
    for (std::size_t limit : {16, 32, 64})
      for (std::size_t budget : {1, 4, 16}) {
        const ListSortChoice how{limit, budget, false};
        // The best of three: one timing of a few milliseconds is at the mercy of a shared machine.
        double s = INFINITY;
        for (int rep = 0; rep < 3; ++rep) {
          copy = sample;
          const auto t = Clock::now();
          for (std::size_t k = 0; k + 1 < starts.size(); ++k)
            sort_list_cpu(std::span<Segment>(copy.data() + starts[k], starts[k + 1] - starts[k]), how);
          s = std::min(s, since(t));
        }
        if (s < best_time) best_time = s, best = how;
      }
    return best;
  }

  int class_of(std::size_t n) const { return n <= small_ ? 0 : n <= medium_ ? 1 : 2; }

  void sort_on_device(Batch& batch) {
    const SegmentLists& lists = *batch.lists;
    const DeviceLists& dev = *batch.device;
    std::vector<BitonicEntry> entries;
    std::vector<uint32_t> counts, firsts;
    uint64_t in_small = 0;
    for (std::size_t i = batch.list_begin; i < batch.list_end; ++i) {
      const uint32_t n = static_cast<uint32_t>(lists.list_size(i));
      ++classes_[class_of(n)];
      if (n <= small_) {
        in_small += n;
        continue;
      }
      const uint32_t local = static_cast<uint32_t>(i - batch.list_begin);
      for (uint32_t c = 0; c < n; c += medium_)
        entries.push_back({static_cast<uint32_t>(std::countr_zero(std::bit_ceil(std::min(medium_, n - c)))), local, 1, c});
      if (n > medium_) {
        counts.push_back(n);
        firsts.push_back(static_cast<uint32_t>(lists.offsets[i] - batch.segment_begin));
      }
    }
    ctx_->run([&](VkCommandBuffer cmd) {
      timer_->reset(cmd);
      timer_->write(cmd, 0);
      const InsertionPush push{dev.list_count(), small_};
      insertion_->dispatch(cmd, {&dev.segments(), &dev.offsets()}, &push, dev.list_count(),
                           {in_small * sizeof(Segment), in_small * sizeof(Segment)});
      compute_barrier(cmd);
      timer_->write(cmd, 1);
    });
    gpu_.device_seconds += timer_->seconds(0, 1);
    ++gpu_.dispatches, ++gpu_.passes;
    gpu_.elements += batch.segment_count();
    network_->sort(std::move(entries), dev, false, gpu_);
    merger_->merge(counts, firsts, medium_, dev, gpu_);
  }

  // Both placements timed on the same synthetic frame (short, medium and a few long lists, in random
  // order), the device's time including the copies to it and back that its placement costs.
  std::string measure_placement() {
    const TileLayout layout(128, 32, 4, 2);
    std::vector<uint32_t> counts(layout.pixel_count());
    std::mt19937 rng(1);
    for (std::size_t i = 0; i < counts.size(); ++i)
      counts[i] = i % 997 == 0 ? 3000 : std::uniform_int_distribution<uint32_t>(0, i % 7 == 0 ? 300 : 40)(rng);
    SegmentLists lists;
    lists.allocate(layout, counts);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (auto& s : lists.segments) s = {u(rng), std::abs(u(rng)), u(rng), u(rng)};
    const SegmentLists original = lists;
    auto time = [&](bool device) {
      lists = original;
      DeviceLists dev(*ctx_);
      std::vector<Batch> batches = plan_batches(lists, DeviceLists::max_segments(*ctx_));
      // The first run compiles the device's shaders; the second is timed.
      double best = INFINITY;
      for (int rep = 0; rep < 2; ++rep) {
        lists = original;
        const auto t = Clock::now();
        for (Batch& b : batches) {
          b.device = &dev;
          if (device) {
            dev.upload(b);
            sort_on_device(b);
            dev.download(b);
          } else {
            sort_on_host(b);
          }
        }
        best = std::min(best, since(t));
      }
      return best;
    };
    const std::optional<ListSortChoice> saved = how_;
    measured_ = {{"host", time(false)}, {"device", time(true)}};
    how_ = saved;
    classes_ = {};
    gpu_ = {};
    return measured_["device"].get<double>() < measured_["host"].get<double>() ? "device" : "host";
  }

  VulkanContext* ctx_;
  uint32_t small_, medium_;
  int threads_;
  std::string placement_;
  std::optional<ListSortChoice> how_;  // measured on the first batch the host sorts
  std::unique_ptr<ComputeKernel> insertion_;
  std::unique_ptr<BitonicNetwork> network_;
  std::unique_ptr<RunMerger> merger_;
  std::unique_ptr<TimestampQueries> timer_;
  GpuSortStats gpu_;
  double seconds_ = 0.0;
  std::array<uint64_t, 3> classes_{};
  nlohmann::json measured_ = nullptr;
};

[[maybe_unused]] const bool registered = SorterRegistry::instance().add(
    {"bucketed",
     "on the device, lists binned by length, each class sorted its own way (insertion / bitonic / chunks + "
     "merge); on the host, the cpu sorter's list sort with its thresholds measured on the first batch; which "
     "of the two is measured at start (exact)",
     {{"placement", std::string("auto"), "where the classes run: measured, or forced", {"auto", "host", "device"}},
      {"small", int64_t{16}, "on the device: lists up to this length are insertion-sorted one per invocation", {}, 1.0,
       256.0},
      {"medium", int64_t{1024}, "lists up to this length get one bitonic network each; longer: chunks + merges", {}, 2.0,
       double(1 << 20)},
      {"threads", int64_t{0}, "host threads; 0 = all cores", {}, 0.0, 1024.0}},
     [](const ModuleEnv& env) { return std::make_unique<BucketedSorter>(env.params, env.vulkan); }});

}  // namespace
}  // namespace strata
