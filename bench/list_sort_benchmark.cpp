// The ways the CPU sorts one pixel's list (insertion sort, std::sort, radix on the depth, ranks in a window
// of neighbours) and sort_list_cpu's choice among them (with radix or std::sort for long disordered lists),
// each on lists of one length, to place its limits. Inputs: depths spread over a narrow range as in one
// pixel (shuffled: the worst case), the same lists arriving nearly in order (a few neighbours swapped, as
// centroid-ordered emission gives), and shuffled only within blocks of 8 (as a lattice visited in storage
// order gives). Items are segments: the counter reads segments per second.
#include <benchmark/benchmark.h>

#include <random>

#include "core/cpu_list_sort.hpp"

namespace strata::bench {
namespace {

constexpr std::size_t kSegmentsPerRound = 1 << 16;

std::vector<Segment> make_lists(std::size_t length, long order) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> depth(2.0f, 2.5f), value(0.0f, 1.0f);
  std::vector<Segment> all(kSegmentsPerRound / length * length);
  for (std::size_t b = 0; b < all.size(); b += length) {
    for (std::size_t i = 0; i < length; ++i) all[b + i] = {depth(rng), value(rng) * 0.01f, value(rng), value(rng)};
    if (order != 0) std::sort(all.begin() + b, all.begin() + b + length, visibility_before);
    if (order == 1)
      for (std::size_t i = 0; i + 1 < length; i += 5) std::swap(all[b + i], all[b + i + 1]);
    if (order == 2)
      for (std::size_t i = 0; i < length; i += 8) std::shuffle(all.begin() + b + i, all.begin() + b + std::min(length, i + 8), rng);
  }
  return all;
}

template <class Sort>
void run(benchmark::State& state, Sort sort) {
  const auto length = static_cast<std::size_t>(state.range(0));
  const std::vector<Segment> input = make_lists(length, state.range(1));
  std::vector<Segment> work;
  for (auto _ : state) {
    state.PauseTiming();
    work = input;
    state.ResumeTiming();
    for (std::size_t b = 0; b < work.size(); b += length) sort(std::span<Segment>(work.data() + b, length));
    benchmark::DoNotOptimize(work.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * work.size()));
  state.SetLabel(state.range(1) == 2 ? "blocks shuffled" : state.range(1) ? "nearly sorted" : "shuffled");
}

void insertion(benchmark::State& s) { run(s, detail::insertion_sort_segments); }
void comparison(benchmark::State& s) {
  run(s, [](std::span<Segment> l) { std::sort(l.begin(), l.end(), visibility_before); });
}
void radix(benchmark::State& s) { run(s, detail::radix_sort_segments); }
void window(benchmark::State& s) {
  run(s, [](std::span<Segment> l) {
    if (!detail::window_rank_sort(l)) detail::radix_sort_segments(l);
  });
}
void chosen(benchmark::State& s) { run(s, [](std::span<Segment> l) { sort_list_cpu(l); }); }
void chosen_comparison(benchmark::State& s) { run(s, [](std::span<Segment> l) { sort_list_cpu(l, {.comparison_sort = true}); }); }

void lengths(benchmark::internal::Benchmark* b, long longest) {
  for (long order : {0, 1, 2})
    for (long n = 8; n <= longest; n *= 2) {
      b->Args({n, order});
      if (n >= 16 && n <= 256) b->Args({n + n / 2, order});
    }
}

BENCHMARK(insertion)->Apply([](auto* b) { lengths(b, 256); });
BENCHMARK(comparison)->Apply([](auto* b) { lengths(b, 4096); });
BENCHMARK(radix)->Apply([](auto* b) { lengths(b, 4096); });
BENCHMARK(window)->Apply([](auto* b) { lengths(b, 4096); });
BENCHMARK(chosen)->Apply([](auto* b) { lengths(b, 4096); });
BENCHMARK(chosen_comparison)->Apply([](auto* b) { lengths(b, 4096); });

}  // namespace
}  // namespace strata::bench

BENCHMARK_MAIN();
