#pragma once
// What every projector shares: cells visited in a chosen order, split over threads, and lists built
// count-then-fill, so that the output is the same for any thread count. Cells are cut into one
// contiguous run per thread; thread t counts its segments per pixel, each pixel's list then holds thread
// 0's segments, then thread 1's, ..., which is exactly the single-threaded incoming order.
#include <algorithm>
#include <bit>
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "cell_order.hpp"
#include "parallel_for.hpp"
#include "segment_lists.hpp"

namespace strata {

// Figures a projection reports (DESIGN.md run-record stats and the projector's own).
struct ProjectionStats {
  std::size_t segments = 0, covered_pixels = 0, longest_list = 0;
  std::vector<std::size_t> histogram;  // lists of length 0, 1, 2–3, 4–7, ..., [2^(k−1), 2^k)
  std::size_t peak_bytes = 0;          // the projection's own buffers at their largest
  int threads = 1;

  nlohmann::json to_json() const;
};

// The two ways a cell's segments are emitted: counted (first pass) or written (second). A kernel may test
// `counting` to skip computing values that the first pass throws away.
struct CountEmit {
  static constexpr bool counting = true;
  uint32_t* count;
  void operator()(std::size_t list, const Segment&) const { ++count[list]; }
  void add(std::size_t list) const { ++count[list]; }
};
struct FillEmit {
  static constexpr bool counting = false;
  Segment* out;
  const uint64_t* offsets;
  uint32_t* at;
  Segment* slot(std::size_t list) const { return out + offsets[list] + at[list]++; }
  void operator()(std::size_t list, const Segment& s) const { *slot(list) = s; }
};

// Runs `project_cell(cell, emit)` for every cell, where emit(list, segment) appends a segment to a list.
// The kernel is called twice per cell (count, then fill) and must emit the same sequence both times.
template <class Kernel>
SegmentLists project_cells(std::size_t cells, const std::vector<uint32_t>& order, const TileLayout& layout, int threads,
                           ProjectionStats& stats, Kernel&& project_cell) {
  const std::size_t pixels = layout.pixel_count();
  const int t_count = std::max(1, std::min<int>(threads > 0 ? threads : hardware_threads(), static_cast<int>(std::max<std::size_t>(cells / 64, 1))));
  auto cell_at = [&](std::size_t n) { return order.empty() ? n : order[n]; };
  auto run_of = [&](int t) { return std::pair<std::size_t, std::size_t>{cells * t / t_count, cells * (t + 1) / t_count}; };

  // Counts, one array per thread; after the prefix they become each thread's write cursor within a list.
  std::vector<std::vector<uint32_t>> cursor(t_count, std::vector<uint32_t>(pixels, 0));
  parallel_for(t_count, t_count, 1, [&](std::size_t b, std::size_t e) {
    for (std::size_t t = b; t < e; ++t) {
      auto [c0, c1] = run_of(static_cast<int>(t));
      const CountEmit emit{cursor[t].data()};
      for (std::size_t n = c0; n < c1; ++n) project_cell(cell_at(n), emit);
    }
  });
  std::vector<uint32_t> totals(pixels, 0);
  for (std::size_t p = 0; p < pixels; ++p) {
    uint32_t sum = 0;
    for (int t = 0; t < t_count; ++t) {
      const uint32_t c = cursor[t][p];
      cursor[t][p] = sum;
      sum += c;
    }
    totals[p] = sum;
  }
  SegmentLists lists;
  lists.allocate(layout, totals);
  parallel_for(t_count, t_count, 1, [&](std::size_t b, std::size_t e) {
    for (std::size_t t = b; t < e; ++t) {
      auto [c0, c1] = run_of(static_cast<int>(t));
      const FillEmit emit{lists.segments.data(), lists.offsets.data(), cursor[t].data()};
      for (std::size_t n = c0; n < c1; ++n) project_cell(cell_at(n), emit);
    }
  });

  stats = {};
  stats.threads = t_count;
  stats.segments = lists.segments.size();
  for (uint32_t n : totals) {
    stats.covered_pixels += n > 0;
    stats.longest_list = std::max<std::size_t>(stats.longest_list, n);
    const std::size_t bucket = n == 0 ? 0 : 1 + static_cast<std::size_t>(std::bit_width(n) - 1);
    if (stats.histogram.size() <= bucket) stats.histogram.resize(bucket + 1, 0);
    ++stats.histogram[bucket];
  }
  stats.peak_bytes = t_count * pixels * sizeof(uint32_t) + pixels * sizeof(uint32_t) + lists.offsets.size() * sizeof(uint64_t) +
                     lists.segments.size() * sizeof(Segment) + order.size() * sizeof(uint32_t);
  return lists;
}

}  // namespace strata
