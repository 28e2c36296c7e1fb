// The CPU compositor's exact list kernel on each instruction set it has (AVX-512, AVX2, SSE2 lanes)
// against integrating every segment by the reference piecewise_segment (the kernel's fallback, and all
// it did before), on lists shaped like a lattice's: scalars walking slowly along the ray, so most
// segments lie within one linear piece of the transfer function. Transfer functions: the default
// (3 points), a narrow opaque band (5 points, more segments crossing a point) and 12 points (beyond the
// kernel's 8, where it reads each lane's piece from memory). Items are segments; one thread.
#include <benchmark/benchmark.h>

#include <random>

#include "compositors/exact_list.hpp"

namespace strata::bench {
namespace {

TransferFunction transfer_function(int which) {
  if (which == 0) return TransferFunction(TransferFunction::default_points(), 0.0, 1.0);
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
  state.SetLabel(state.range(1) == 0 ? "default" : state.range(1) == 1 ? "band" : "12 points");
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
  for (long tf : {0, 1, 2})
    for (long n : {8, 64, 330}) b->Args({n, tf});
}

BENCHMARK(reference)->Apply(cases);
BENCHMARK(sse2)->Apply(cases);
BENCHMARK(avx2)->Apply(cases);
BENCHMARK(avx512)->Apply(cases);

}  // namespace
}  // namespace strata::bench

BENCHMARK_MAIN();
