// On the device, lists binned by length class, each class sorted by the method that suits it
// (segmented_sort.hpp: a thread, a subgroup or a workgroup per list, chunks and merges beyond), the classes'
// bounds measured on the device when the sorter is made unless given. Whether the device or the host
// sorts is measured too, on synthetic lists, and the faster placement kept. On the host there are no
// classes: it is the `cpu` sorter's list sort (which already picks insertion or radix per list by its
// length and order) with its thresholds measured on the first batch's real lists. Exact either way.
#include <algorithm>
#include <bit>
#include <chrono>
#include <optional>
#include <random>

#include "core/cpu_list_sort.hpp"
#include "core/error.hpp"
#include "core/parallel_for.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "core/vulkan/segmented_sort.hpp"

namespace strata {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

class BucketedSorter final : public Sorter {
 public:
  BucketedSorter(const ModuleParams& p, VulkanContext* ctx)
      : ctx_(ctx), threads_(static_cast<int>(p.integer("threads"))), placement_(p.text("placement")) {
    if (placement_ == "device" && !ctx_) throw Error("render.sorter (bucketed): placement = \"device\" needs a Vulkan device");
    if (ctx_ && placement_ != "host") {
      classes_ = std::make_unique<SegmentedSort>(*ctx_);
      const ClassBounds given{uint32_t(p.integer("thread_max")), uint32_t(p.integer("subgroup_max")), uint32_t(p.integer("workgroup_max"))};
      measure_on_first_batch_ = given.thread == 0 && given.subgroup == 0 && given.workgroup == 0;
      if (measure_on_first_batch_) classes_->measure();
      else classes_->set_bounds(given);
    }
    if (placement_ == "auto") placement_ = ctx_ ? measure_placement() : "host";
  }

  Residence residence() const override { return placement_ == "device" ? Residence::device : Residence::host; }
  bool exact() const override { return true; }
  // On the device its classes are counted there; only the first batch, its bounds measured on that
  // batch's own lists, reads them on the host.
  bool reads_list_sizes(std::size_t) const override { return placement_ != "device" || measure_on_first_batch_; }
  void begin_frame() override {
    gpu_ = {}, seconds_ = 0.0;
    if (classes_) classes_->reset_counts();
  }

  void sort(Batch& batch) override {
    const auto start = Clock::now();
    if (placement_ == "device") sort_on_device(batch);
    else sort_on_host(batch);
    seconds_ += since(start);
  }

  nlohmann::json report() const override {
    nlohmann::json j = {{"seconds", seconds_}, {"placement", placement_}, {"placement_measured_s", measured_}};
    if (placement_ == "device") {
      j["classes"] = classes_->report();
    } else {
      j["host_method"] = "the cpu sorter's list sort, thresholds measured";
      j["insertion_limit"] = how_ ? int64_t(how_->insertion_limit) : -1;
      j["shift_budget"] = how_ ? int64_t(how_->shift_budget) : -1;
      if (how_) j["window_rank"] = how_->window_rank;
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
    for (bool window : {true, false})
      for (std::size_t limit : {16, 32, 64})
        for (std::size_t budget : {1, 4, 16}) {
          const ListSortChoice how{limit, budget, false, window};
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

  void sort_on_device(Batch& batch) {
    // The bounds measured on random lists until the first batch's own lists can tell.
    if (measure_on_first_batch_) {
      classes_->measure_on(batch);
      classes_->reset_counts();
      measure_on_first_batch_ = false;
    }
    classes_->sort(batch, gpu_);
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
    classes_->reset_counts();
    gpu_ = {};
    return measured_["device"].get<double>() < measured_["host"].get<double>() ? "device" : "host";
  }

  VulkanContext* ctx_;
  int threads_;
  std::string placement_;
  std::optional<ListSortChoice> how_;  // measured on the first batch the host sorts
  std::unique_ptr<SegmentedSort> classes_;  // the device's classes, where the device may sort
  bool measure_on_first_batch_ = false;
  GpuSortStats gpu_;
  double seconds_ = 0.0;
  nlohmann::json measured_ = nullptr;
};

[[maybe_unused]] const bool registered = SorterRegistry::instance().add(
    {"bucketed",
     "on the device, lists binned by length into classes (a thread: insertion; a subgroup: bitonic in registers "
     "across lanes; a workgroup: bitonic in shared memory up to 1024; longer: chunks + merges), the bounds measured "
     "on the device at start; on the host, the cpu sorter's list sort with its thresholds measured on the first "
     "batch; which of the two is measured at start (exact)",
     {{"placement", std::string("auto"), "where the classes run: measured, or forced", {"auto", "host", "device"}},
      {"thread_max", int64_t{0}, "device: longest list of the thread class (0 for all three: measured at start)", {}, 0.0,
       1024.0},
      {"subgroup_max", int64_t{0}, "device: longest list of the subgroup class (at most min subgroup size x 8)", {}, 0.0,
       1024.0},
      {"workgroup_max", int64_t{0}, "device: longest list of the workgroup class (at most 1024); longer lists are chunked "
       "and merged", {}, 0.0, 1024.0},
      {"threads", int64_t{0}, "host threads; 0 = all cores", {}, 0.0, 1024.0}},
     [](const ModuleEnv& env) { return std::make_unique<BucketedSorter>(env.params, env.vulkan); }});

}  // namespace
}  // namespace strata
