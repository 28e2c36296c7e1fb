// The lists sorted natively on the CPU (each segment ranked among its neighbours in vector lanes where
// that places it, insertion sort for short nearly ordered lists, radix on the depth or std::sort beyond),
// lists spread over threads: the honest baseline for a machine without a GPU.
#include <chrono>

#include "core/cpu_list_sort.hpp"
#include "core/list_gather.hpp"
#include "core/parallel_for.hpp"
#include "core/sorter.hpp"

namespace strata {
namespace {

class CpuSorter final : public Sorter {
 public:
  explicit CpuSorter(const ModuleParams& p)
      : threads_(static_cast<int>(p.integer("threads"))),
        how_{static_cast<std::size_t>(p.integer("insertion_limit")), static_cast<std::size_t>(p.integer("shift_budget")),
             p.text("long_lists") == "std_sort", p.flag("window_rank")} {}

  Residence residence() const override { return Residence::host; }
  bool exact() const override { return true; }
  // From an MPI compositor's received shares each list is ranked straight into place: the gather is the
  // sort's first read, and no pass over the frame copies the lists in before it.
  bool gathers_lists() const override { return true; }
  void begin_frame() override { seconds_ = 0.0, lists_ = 0; }

  void sort(Batch& batch) override {
    const auto start = std::chrono::steady_clock::now();
    SegmentLists& lists = *batch.lists;
    // Grains of lists rather than single lists: most lists are short, and per-task overhead would dominate.
    parallel_for(batch.list_count(), threads_, 256, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = batch.list_begin + b; i < batch.list_begin + e; ++i) {
        if (batch.gather)
          sort_list_cpu_gathered(lists.list(i), [&](Segment* out) { batch.gather->gather_list(i, out); }, how_);
        else
          sort_list_cpu(lists.list(i), how_);
      }
    });
    lists_ += batch.list_count();
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  nlohmann::json report() const override {
    return {{"lists", lists_}, {"seconds", seconds_}, {"threads", threads_}, {"long_lists", how_.comparison_sort ? "std_sort" : "radix"},
            {"window_rank", how_.window_rank}, {"passes", 1}, {"dispatches", 0},
            {"device_seconds", 0.0}};
  }

 private:
  int threads_;
  ListSortChoice how_;
  double seconds_ = 0.0;
  std::size_t lists_ = 0;
};

[[maybe_unused]] const bool registered = SorterRegistry::instance().add(
    {"cpu",
     "the lists sorted on the CPU: ranks among 16 neighbours each side in vector lanes, insertion sort for short nearly "
     "ordered lists, radix beyond, threaded (exact)",
     {{"threads", int64_t{0}, "worker threads; 0 = all cores", {}, 0.0, 1024.0},
      {"window_rank", true,
       "rank each segment among its 16 neighbours either side, in vector lanes (no branch to mispredict), where that "
       "places every segment of the list (checked)", {}},
      {"insertion_limit", int64_t{32}, "lists up to this length use insertion sort (with window_rank: when nearly ordered)", {}, 0.0, 4096.0},
      {"shift_budget", int64_t{4}, "longer lists stay with insertion sort while it shifts at most this many per segment",
       {}, 0.0, 1e6},
      {"long_lists", std::string("radix"), "longer lists that are not nearly ordered: radix on the depth, or std::sort",
       {"radix", "std_sort"}}},
     [](const ModuleEnv& env) { return std::make_unique<CpuSorter>(env.params); }});

}  // namespace
}  // namespace strata
