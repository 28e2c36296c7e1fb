// The CPU compositor's exact list kernel on each instruction set it has (AVX-512, AVX2, SSE2 lanes)
// against integrating every segment by the reference piecewise_segment (all it did before), on lists
// shaped like a lattice's: scalars walking slowly along the ray, so most segments lie within one linear
// piece of the transfer function. Transfer functions: the default (3 points), a narrow opaque band
// (5 points, more segments crossing a point), 12 points (beyond the 8 whose pieces the kernel selects as
// it counts them) and configs/paraview.toml's 9 points. Items are segments; one thread.
//
// Then the whole fused exact path (`cpu` compositor, `fused = true`: each list sorted and composited in
// one pass) on the ParaView-style scene's own lists, as its projector leaves them, with each of those
// transfer functions and 1 and 2 threads: ns per segment, the share of segments that cross a control point
// (the ones the kernel cuts into pieces) and of those thick enough, with a colour change, to need Ψ by quadrature.
#include <benchmark/benchmark.h>

#include <chrono>
#include <random>

#include "bench/benchmark_main.hpp"
#include "compositors/exact_list.hpp"
#include "core/compositor.hpp"
#include "core/mesh/mesh_source.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/projector.hpp"

namespace strata::bench {
namespace {

const std::string kParaview = std::string(STRATA_SOURCE_DIR) + "/configs/paraview.toml";

TransferFunction transfer_function(int which) {
  if (which == 0) return TransferFunction(TransferFunction::default_points(), 0.0, 1.0);
  if (which == 3) return TransferFunction(*load_scene(kParaview).tf_points, 0.0, 1.0);
  if (which == 1)
    return TransferFunction({{0.0, 0.1, 0.1, 0.6, 0.05}, {0.49, 0.1, 0.1, 0.6, 0.05}, {0.5, 1.0, 0.1, 0.0, 300.0},
                             {0.51, 0.1, 0.1, 0.6, 0.05}, {1.0, 0.9, 0.9, 0.2, 0.5}},
                            0.0, 1.0);
  std::vector<ControlPoint> points;
  for (int i = 0; i < 12; ++i) points.push_back({i / 11.0, i / 11.0, 0.5, 1.0 - i / 11.0, 1.0 + i});
  return TransferFunction(points, 0.0, 1.0);
}

std::vector<Segment> make_lists(std::size_t length) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<Segment> all(std::max<std::size_t>(1 << 16, length) / length * length);
  for (std::size_t b = 0; b < all.size(); b += length) {
    float s = unit(rng);
    for (std::size_t k = 0; k < length; ++k) {
      const float next = std::clamp(s + 0.004f * (unit(rng) - 0.5f), 0.0f, 1.0f);
      all[b + k] = {1.0f - 0.001f * k, 0.008f * unit(rng), s, next};
      s = next;
    }
  }
  return all;
}

glm::vec4 per_segment(const ExactTable& t, std::span<const Segment> l) {
  glm::dvec4 acc(0.0);
  for (const Segment& s : l) {
    const SegmentResult r = piecewise_segment(t.points, (s.s_front - t.range_min) * t.range_scale,
                                              (s.s_back - t.range_min) * t.range_scale, s.length,
                                              [](double p, double q) { return psi_gl<double>(p, q); });
    const double alpha = r.depth < 1e-2 ? opacity_of(r.depth) : 1.0 - r.transmittance;
    acc = glm::dvec4(r.colour + glm::dvec3(acc) * (1.0 - alpha), alpha + acc.a * (1.0 - alpha));
  }
  return glm::vec4(acc);
}

const char* label(int tf) { return tf == 0 ? "default" : tf == 1 ? "band" : tf == 2 ? "12 points" : "paraview 9 points"; }

template <class Composite>
void run(benchmark::State& state, Composite composite) {
  const auto length = static_cast<std::size_t>(state.range(0));
  const TransferFunction tf = transfer_function(static_cast<int>(state.range(1)));
  const ExactTable table(tf, 0.0, 1.0);
  const std::vector<Segment> lists = make_lists(length);
  for (auto _ : state)
    for (std::size_t b = 0; b < lists.size(); b += length)
      benchmark::DoNotOptimize(composite(table, std::span<const Segment>(lists.data() + b, length)));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * lists.size()));
  state.SetLabel(label(static_cast<int>(state.range(1))));
}

void reference(benchmark::State& s) { run(s, per_segment); }
void lanes(benchmark::State& s, LaneSet set) {
  const bool runs = set == LaneSet::portable || (set == LaneSet::avx2 && __builtin_cpu_supports("avx2")) ||
                    (set == LaneSet::avx512 && best_lane_set() == LaneSet::avx512);
  if (!runs) {
    s.SkipWithError("this CPU lacks the instruction set");
    return;
  }
  run(s, [set](const ExactTable& t, std::span<const Segment> l) { return composite_exact(t, l, set); });
}
void sse2(benchmark::State& s) { lanes(s, LaneSet::portable); }
void avx2(benchmark::State& s) { lanes(s, LaneSet::avx2); }
void avx512(benchmark::State& s) { lanes(s, LaneSet::avx512); }

void cases(benchmark::internal::Benchmark* b) {
  for (long tf : {0, 1, 2, 3})
    for (long n : {8, 64, 330}) b->Args({n, tf});
}

// The ParaView-style scene's lists from auto's projector, unsorted, projected once.
struct SceneLists {
  SegmentLists lists;
  std::size_t segments;
};
const SceneLists& paraview_lists() {
  static const SceneLists scene = [] {
    const Scene s = load_scene(kParaview);
    const Mesh mesh = load_mesh(s.mesh);
    const Camera camera = make_camera(s.camera, s.width, s.height, compute_stats(mesh));
    auto projector = create_module<Projector>(s.projector.name, s.projector.params, s.projector.where, nullptr);
    SegmentLists lists = projector->project(mesh, camera, TileLayout(s.width, s.height, s.tiles_x, s.tiles_y));
    const std::size_t n = lists.segments.size();
    return SceneLists{std::move(lists), n};
  }();
  return scene;
}

void fused(benchmark::State& state) {
  const TransferFunction tf = transfer_function(static_cast<int>(state.range(0)));
  const int threads = static_cast<int>(state.range(1));
  const SceneLists& scene = paraview_lists();
  auto compositor = create_module<Compositor>(
      "cpu", toml::table{{"method", "exact"}, {"fused", true}, {"threads", threads}}, "bench", nullptr);
  std::vector<glm::vec4> rgba(scene.lists.list_count());
  for (auto _ : state) {
    SegmentLists work = scene.lists;  // unsorted again: the fused path sorts each list as it goes
    compositor->begin_frame(tf);
    const auto start = std::chrono::steady_clock::now();
    for (const Batch& b : plan_batches(work, UINT64_MAX)) compositor->composite(b, std::span(rgba).subspan(b.list_begin, b.list_count()));
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  // The share of segments a control point cuts (strictly inside the segment's scalar range), and of the
  // others the share that are thick (optical depth above 0.1) with a colour change, whose Ψ takes quadrature.
  std::size_t crossing = 0, graded = 0;
  for (const Segment& s : scene.lists.segments) {
    const double a = tf.normalise(s.s_front), b = tf.normalise(s.s_back), lo = std::min(a, b), hi = std::max(a, b);
    bool cut = false;
    for (const ControlPoint& p : tf.points()) cut |= p.s > lo && p.s < hi;
    crossing += cut;
    const TransferSample x = tf.at(a), y = tf.at(b);
    graded += !cut && 0.5 * (x.tau + y.tau) * s.length > 0.1 && (x.r != y.r || x.g != y.g || x.b != y.b);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * scene.segments));
  state.counters["segments"] = double(scene.segments);
  state.counters["crossing_share"] = double(crossing) / double(scene.segments);
  state.counters["quadrature_share"] = double(graded) / double(scene.segments);
  state.SetLabel(label(static_cast<int>(state.range(0))));
}

void register_all() {
  const std::pair<const char*, void (*)(benchmark::State&)> kernels[] = {
      {"reference", reference}, {"sse2", sse2}, {"avx2", avx2}, {"avx512", avx512}};
  for (const auto& [name, f] : kernels) benchmark::RegisterBenchmark(name, f)->Apply(cases);
  for (long tf : {0, 1, 2, 3})
    for (long threads : {1, 2})
      benchmark::RegisterBenchmark("fused/paraview", fused)
          ->Args({tf, threads})
          ->ArgNames({"tf", "threads"})
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1)
          ->Repetitions(5);
}

}  // namespace
}  // namespace strata::bench

int main(int argc, char** argv) { return strata::bench::run_benchmarks(argc, argv, strata::bench::register_all); }
