// Every registered sorter on the same lists: lattices of rising depth complexity, the default scene and
// the shared real meshes. Time per iteration is the sorter's own: GPU-timestamp device time for device
// sorters, wall time for host ones (the copy to and from the device is counted apart, in upload_s).
// Counters: segments/s (items), longest list, inversions left.
#include <benchmark/benchmark.h>

#include <chrono>

#include "bench/bench_scenes.hpp"
#include "bench/benchmark_main.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata::bench {
namespace {

VulkanContext& vulkan() {
  static VulkanContext ctx(VulkanContext::Options{"auto", false, {}, {}});
  return ctx;
}

void run_sorter(benchmark::State& state, const BenchScene& scene, const std::string& sorter_name, const std::string& params) {
  const SegmentLists& original = scene_lists(scene);
  auto sorter = create_module<Sorter>(sorter_name, toml::parse(params), "bench", &vulkan());
  const bool device = sorter->residence() == Residence::device;
  DeviceLists dev(vulkan());
  SegmentLists lists = original;
  std::size_t inversions = 0;
  double upload = 0.0;
  auto sort_once = [&]() {
    lists = original;
    sorter->begin_frame();
    double host_seconds = 0.0;
    for (Batch& b : plan_batches(lists, device ? DeviceLists::max_segments(vulkan()) : UINT64_MAX)) {
      b.device = &dev;
      auto t = std::chrono::steady_clock::now();
      if (device) dev.upload(b);
      upload += std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
      t = std::chrono::steady_clock::now();
      sorter->sort(b);
      host_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
      if (device) dev.download(b);
    }
    inversions = count_inversions(lists);
    return device ? sorter->report()["device_seconds"].get<double>() : host_seconds;
  };
  sort_once();  // warm-up: shader compilation, first touch, bucketed's measurement
  upload = 0.0;
  for (auto _ : state) state.SetIterationTime(sort_once());
  const ListStats ls = list_stats(original);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * ls.segments));
  state.counters["segments"] = static_cast<double>(ls.segments);
  state.counters["longest_list"] = static_cast<double>(ls.longest_list);
  state.counters["inversions"] = static_cast<double>(inversions);
  state.counters["upload_s"] = upload / static_cast<double>(state.iterations());
  state.counters["device"] = device ? 1 : 0;
}

// "name key=value key=value" → name and a TOML table text.
std::pair<std::string, std::string> split_variant(const std::string& v) {
  const auto space = v.find(' ');
  std::string params = space == std::string::npos ? "" : v.substr(space + 1);
  std::replace(params.begin(), params.end(), ' ', '\n');
  return {v.substr(0, space), params};
}

void register_all() {
  std::vector<std::string> variants;
  for (const auto* e : SorterRegistry::instance().entries()) variants.push_back(e->name);
  for (const char* v : {"radix key_bits=16", "radix key_bits=24", "kbuffer k=16"}) variants.push_back(v);
  for (const auto& scene : sorter_scenes())
    for (const auto& v : variants) {
      const auto [name, params] = split_variant(v);
      std::string label = v;
      std::replace(label.begin(), label.end(), ' ', ':');
      benchmark::RegisterBenchmark(("sort/" + scene.name + "/" + label).c_str(),
                                   [scene, name = name, params = params](benchmark::State& s) { run_sorter(s, scene, name, params); })
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond)
          ->Iterations(3);
    }
}

}  // namespace
}  // namespace strata::bench

int main(int argc, char** argv) {
  return strata::bench::run_benchmarks(argc, argv, strata::bench::register_all, &strata::bench::vulkan());
}
