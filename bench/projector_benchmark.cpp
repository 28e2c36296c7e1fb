// Every registered projector at 1 and 2 threads on a lattice of 3 M cells at 1024² (in stored and in
// centroid order), on two shared real meshes (as1_assembly, pulley) at 1024² and on the ParaView-style scene
// (configs/paraview.toml, 384 k cells at 512²): tets/s, segments/s for the whole projection (lists built),
// and its peak memory against 1.5 × (mesh bytes + 16 B per segment); a probe of how much a second thread
// gets here; and what `projector = auto` picks on this CPU, so that the summary can set the ranking
// auto follows (core/auto_modules.cpp) beside the measured one.
#include <benchmark/benchmark.h>

#include <chrono>
#include <map>

#include "bench/benchmark_main.hpp"
#include "core/auto_modules.hpp"
#include "core/error.hpp"
#include "core/mesh/mesh_source.hpp"
#include "core/parallel_for.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/projector.hpp"

namespace strata::bench {
namespace {

const std::string kSource = STRATA_SOURCE_DIR;

struct Loaded {
  Mesh mesh;
  Camera camera;
  TileLayout layout;
};

const Loaded& scene(const std::string& name) {
  static std::map<std::string, Loaded> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  const std::string text =
      name == "lattice80"
          ? std::string("[mesh]\ngenerate = \"lattice\"\ncells = 80\n")
          : "[mesh]\npath = \"" + kSource + "/tests/data/" + name + ".vtk\"\n";
  const Scene s = name == "paraview" ? load_scene(kSource + "/configs/paraview.toml")
                                     : parse_scene(toml::parse(text + "[image]\nwidth = 1024\nheight = 1024\n[render]\ntiles = [4, 4]\n"), ".");
  Loaded l{load_mesh(s.mesh), {}, {}};
  l.camera = make_camera(s.camera, s.width, s.height, compute_stats(l.mesh));
  l.layout = TileLayout(s.width, s.height, s.tiles_x, s.tiles_y);
  return cache.emplace(name, std::move(l)).first->second;
}

void run(benchmark::State& state, const std::string& scene_name, const std::string& projector, int threads,
         const std::string& order) {
  const Loaded& sc = scene(scene_name);
  toml::table params{{"threads", threads}, {"order", order}};
  ModuleInstance<Projector> p;
  try {
    p = create_module<Projector>(projector, params, "bench", nullptr);
  } catch (const Error& e) {  // e.g. an instruction set this CPU lacks
    state.SkipWithError(e.what());
    return;
  }
  std::size_t segments = 0;
  nlohmann::json report;
  p->recycle(p->project(sc.mesh, sc.camera, sc.layout));  // warm-up: the steady state reuses a frame's memory
  for (auto _ : state) {
    SegmentLists lists = p->project(sc.mesh, sc.camera, sc.layout);
    segments = lists.segments.size();
    benchmark::DoNotOptimize(lists.segments.data());
    report = p->report();
    p->recycle(std::move(lists));
  }
  const double mesh_bytes = sc.mesh.positions.size() * sizeof(glm::vec3) + sc.mesh.tets.size() * sizeof(glm::uvec4) +
                            sc.mesh.scalars.size() * sizeof(float);
  const double bound = 1.5 * (mesh_bytes + 16.0 * segments);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * segments));
  state.counters["tets_per_s"] = benchmark::Counter(double(sc.mesh.tets.size()) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["segments"] = double(segments);
  state.counters["width"] = double(sc.camera.width);
  state.counters["peak_bytes"] = report["peak_bytes"].get<double>();
  state.counters["peak_over_bound"] = report["peak_bytes"].get<double>() / bound;
  state.counters["bin_s"] = report["seconds"]["bin"].get<double>();
  state.counters["count_s"] = report["seconds"]["count"].get<double>();
  state.counters["fill_s"] = report["seconds"]["fill"].get<double>();
}

// What this machine gives a second thread while the benchmarks run: the same fixed integer loop (four
// chains of xorshift, no memory) on each of `threads` threads, started as the projectors start theirs. On a
// shared host one vCPU may run slower while both are busy; the loop's 2-thread ratio says by how much,
// measured among the projectors' frames.
void machine_probe(benchmark::State& state, int threads) {
  constexpr uint64_t kSteps = uint64_t{1} << 25;
  for (auto _ : state) {
    std::vector<uint64_t> out(static_cast<std::size_t>(threads));
    parallel_for(out.size(), threads, 1, [&](std::size_t b, std::size_t e) {
      for (std::size_t k = b; k < e; ++k) {
        uint64_t x[4] = {k + 1, k + 2, k + 3, k + 4};
        for (uint64_t n = 0; n < kSteps; ++n)
          for (uint64_t& v : x) v ^= v << 13, v ^= v >> 7, v ^= v << 17;
        out[k] = x[0] ^ x[1] ^ x[2] ^ x[3];
      }
    });
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * threads * kSteps));
}

// Each figure is the median of a scene's frames, one frame per repetition: run with
// --benchmark_enable_random_interleaving (as `make bench-projectors` does), so that a noisy spell on this
// shared machine spreads over every projector instead of landing on one. The real meshes' and the
// ParaView-style scene's frames are ten times shorter than the lattice's, so a spell covers more of them:
// they take three times the frames. The lattice once more with order = centroid (the cells sorted back to
// front each frame, as the k-buffer wants): three frames, for what the sort and the scattered visits cost.
void register_all() {
  struct Case {
    const char* label;
    const char* scene;
    const char* order;
    int repetitions;
  };
  for (const Case& c : {Case{"lattice80", "lattice80", "incoming", 5}, Case{"as1_assembly", "as1_assembly", "incoming", 15},
                        Case{"pulley", "pulley", "incoming", 15}, Case{"paraview", "paraview", "incoming", 15},
                        Case{"lattice80_centroid", "lattice80", "centroid", 3}})
    for (const auto* e : ProjectorRegistry::instance().entries())
      // A device projector is measured beside these by bench/device_projection.py, on its device.
      if (!e->needs_vulkan)
      for (int t : {1, 2})
        benchmark::RegisterBenchmark((std::string("project/") + c.label + "/" + e->name + "/threads:" + std::to_string(t)).c_str(),
                                     [c, name = e->name, t](benchmark::State& s) { run(s, c.scene, name, t, c.order); })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime()
            ->Iterations(1)
            ->Repetitions(c.repetitions);
  for (int t : {1, 2})
    benchmark::RegisterBenchmark(("machine/probe/integer_loop/threads:" + std::to_string(t)).c_str(),
                                 [t](benchmark::State& s) { machine_probe(s, t); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->Iterations(1)
        ->Repetitions(15);
}

}  // namespace
}  // namespace strata::bench

int main(int argc, char** argv) {
  benchmark::AddCustomContext("auto_projector", strata::auto_projector().reason);
  return strata::bench::run_benchmarks(argc, argv, strata::bench::register_all);
}
