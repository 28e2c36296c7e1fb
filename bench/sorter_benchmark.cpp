// Every registered sorter on the same lists: lattices of rising depth complexity, the default scene, the
// deep scenes (lists of 5,100 and 50,100 segments) and the shared real meshes. Time per iteration is the
// sorter's own: GPU-timestamp device time for device sorters, wall time for host ones (the copy to and
// from the device is counted apart, in upload_s). Counters: segments/s (items), longest list, inversions
// left, the bytes the sorter's kernels read and wrote per segment (work counters), and the device's
// memory-bound limit for these lists: 32 B a segment over its copy bandwidth (copy_bandwidth.hpp), the
// same for every method. A sorter that refuses the lists (bitonic past D) is reported as an error.
#include <benchmark/benchmark.h>

#include <chrono>

#include "bench/bench_scenes.hpp"
#include "bench/benchmark_main.hpp"
#include "bench/copy_bandwidth.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata::bench {
namespace {

VulkanContext& vulkan() {
  static VulkanContext ctx(VulkanContext::Options{});
  return ctx;
}

double bandwidth() {
  static const double b = copy_bandwidth(vulkan());
  return b;
}

void run_sorter(benchmark::State& state, const BenchScene& scene, const std::string& sorter_name, const std::string& params) {
  const SegmentLists& original = scene_lists(scene);
  auto sorter = create_module<Sorter>(sorter_name, toml::parse(params), "bench", &vulkan());
  const bool device = sorter->residence() == Residence::device;
  DeviceLists dev(vulkan());
  SegmentLists lists = original;
  std::size_t inversions = 0;
  double upload = 0.0;
  WorkCounters work;
  auto sort_once = [&]() {
    lists = original;
    sorter->begin_frame();
    work = {};
    double host_seconds = 0.0;
    for (Batch& b : plan_batches(lists, device ? DeviceLists::max_segments(vulkan()) : UINT64_MAX)) {
      b.device = &dev;
      auto t = std::chrono::steady_clock::now();
      if (device) dev.upload(b);
      upload += std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
      const WorkCounters w0 = vulkan().work();
      t = std::chrono::steady_clock::now();
      sorter->sort(b);
      host_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
      work += vulkan().work() - w0;
      if (device) dev.download(b);
    }
    inversions = count_inversions(lists);
    return device ? sorter->report()["device_seconds"].get<double>() : host_seconds;
  };
  try {
    sort_once();  // warm-up: shader compilation, first touch, bucketed's measurement
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    for (auto _ : state) {
    }
    return;
  }
  upload = 0.0;
  for (auto _ : state) state.SetIterationTime(sort_once());
  const ListStats ls = list_stats(original);
  if (device) {
    state.counters["bytes_per_segment"] = double(work.bytes_read + work.bytes_written) / double(std::max<std::size_t>(ls.segments, 1));
    state.counters["limit_s"] = 32.0 * double(ls.segments) / bandwidth();
    state.counters["copy_bandwidth"] = bandwidth();
  }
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
  for (const char* v : {"radix key_bits=16", "radix key_bits=24", "kbuffer k=16", "bucketed placement=\"device\""})
    variants.push_back(v);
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
