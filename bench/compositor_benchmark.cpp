// Every registered compositor (and the sampled one at several sample counts) on the same sorted lists:
// lattices of rising depth complexity, the default scene and two shared real meshes. Time per
// iteration is the compositor's own: GPU-timestamp device time for device compositors, wall time for
// host ones (the list upload is counted apart, in upload_s). Counters: segments/s (items), and the RMSE
// of its image against the reference compositor's on the same lists, so speed and accuracy sit together.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "bench/bench_scenes.hpp"
#include "bench/benchmark_main.hpp"
#include "core/compositor.hpp"
#include "core/cpu_list_sort.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata::bench {
namespace {

VulkanContext& vulkan() {
  static VulkanContext ctx(VulkanContext::Options{"auto", false, {}, {}});
  return ctx;
}

const SegmentLists& sorted_lists(const BenchScene& scene) {
  static std::map<std::string, SegmentLists> cache;
  auto it = cache.find(scene.name);
  if (it != cache.end()) return it->second;
  SegmentLists lists = scene_lists(scene);
  for (std::size_t l = 0; l < lists.list_count(); ++l) sort_list_cpu(lists.list(l));
  return cache.emplace(scene.name, std::move(lists)).first->second;
}

std::vector<glm::vec4> composite_all(Compositor& compositor, const SegmentLists& lists, const TransferFunction& tf,
                                     DeviceLists& dev, double* host_seconds, double* upload_seconds) {
  const bool device = compositor.residence() == Residence::device;
  std::vector<glm::vec4> rgba(lists.list_count());
  compositor.begin_frame(tf);
  SegmentLists copy = lists;
  for (Batch& b : plan_batches(copy, device ? DeviceLists::max_segments(vulkan()) : UINT64_MAX)) {
    b.device = &dev;
    auto t = std::chrono::steady_clock::now();
    if (device) dev.upload(b);
    *upload_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    t = std::chrono::steady_clock::now();
    compositor.composite(b, std::span(rgba).subspan(b.list_begin, b.list_count()));
    *host_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  }
  return rgba;
}

const std::vector<glm::vec4>& reference_image(const BenchScene& scene) {
  static std::map<std::string, std::vector<glm::vec4>> cache;
  auto it = cache.find(scene.name);
  if (it != cache.end()) return it->second;
  auto reference = create_module<Compositor>("reference", {}, "bench", &vulkan());
  DeviceLists dev(vulkan());
  double unused = 0.0, unused_upload = 0.0;
  return cache
      .emplace(scene.name, composite_all(*reference.impl, sorted_lists(scene), projected_scene(scene).tf, dev, &unused,
                                         &unused_upload))
      .first->second;
}

void run_compositor(benchmark::State& state, const BenchScene& scene, const std::string& name, const std::string& params) {
  const SegmentLists& lists = sorted_lists(scene);
  const TransferFunction& tf = projected_scene(scene).tf;
  auto compositor = create_module<Compositor>(name, toml::parse(params), "bench", &vulkan());
  const bool device = compositor->residence() == Residence::device;
  DeviceLists dev(vulkan());
  double upload = 0.0;
  std::vector<glm::vec4> rgba;
  auto once = [&]() {
    double host = 0.0;
    rgba = composite_all(*compositor.impl, lists, tf, dev, &host, &upload);
    return device ? compositor->report()["device_seconds"].get<double>() : host;
  };
  once();  // warm-up: shader compilation, tables, first touch
  upload = 0.0;
  for (auto _ : state) state.SetIterationTime(once());
  const std::vector<glm::vec4>& truth = reference_image(scene);
  double sum = 0.0;
  for (std::size_t i = 0; i < rgba.size(); ++i)
    for (int c = 0; c < 4; ++c) sum += std::pow(double(rgba[i][c]) - double(truth[i][c]), 2);
  const ListStats ls = list_stats(lists);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * ls.segments));
  state.counters["segments"] = static_cast<double>(ls.segments);
  state.counters["longest_list"] = static_cast<double>(ls.longest_list);
  state.counters["rmse_vs_reference"] = rgba.empty() ? 0.0 : std::sqrt(sum / (4.0 * double(rgba.size())));
  state.counters["upload_s"] = upload / static_cast<double>(state.iterations());
  state.counters["device"] = device ? 1 : 0;
}

std::vector<BenchScene> compositor_scenes() {
  std::vector<BenchScene> scenes;
  for (const BenchScene& s : sorter_scenes())
    if (s.name == "lattice16" || s.name == "lattice48" || s.name == "default" || s.name == "pulley") scenes.push_back(s);
  return scenes;
}

void register_all() {
  std::vector<std::pair<std::string, std::string>> variants;  // label, params
  for (const auto* e : CompositorRegistry::instance().entries()) variants.emplace_back(e->name, "");
  for (int samples : {4, 16, 64}) variants.emplace_back("sampled:samples=" + std::to_string(samples), "samples = " + std::to_string(samples));
  for (const auto& scene : compositor_scenes())
    for (const auto& [label, params] : variants) {
      const std::string name = label.substr(0, label.find(':'));
      benchmark::RegisterBenchmark(("composite/" + scene.name + "/" + label).c_str(),
                                   [scene, name, params = params](benchmark::State& s) { run_compositor(s, scene, name, params); })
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
