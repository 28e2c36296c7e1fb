// The span rasteriser's edge lines (every row's bound from one double division) against its __int128 edge
// walk (exact integers stepped row by row), on random edges of small cells, many of them through pixel
// centres or a few units off them, where dropping the subpixel remainder or a rounding error would move a
// bound by one.
#include <gtest/gtest.h>

#include <random>

#include "projectors/span_projector.hpp"

namespace strata {
namespace {

TEST(EdgeLines, EveryRowsBoundIsTheExactWalks) {
  std::mt19937_64 rng(11);
  // Local coordinates below 2^30 − 2^24 units (the lines' range): anywhere, on a pixel centre, or a few
  // units off one.
  std::uniform_int_distribution<int64_t> any(-(int64_t{1} << 29), int64_t{1} << 29), near(-3, 3), short_edge(-(1 << 23), 1 << 23);
  std::uniform_int_distribution<int> centre(-20, 60), coin(0, 3), size(1, 64);
  auto coordinate = [&] {
    const int kind = coin(rng);
    return kind == 0 ? any(rng) : pixel_centre(centre(rng)) + (kind == 1 ? near(rng) : 0);
  };
  std::array<int, 6> from, to;
  for (int e = 0; e < 6; ++e) from[e] = kEdges[e][0], to[e] = kEdges[e][1];
  int compared = 0, horizontal = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    std::array<SnappedPoint, 4> q;
    for (auto& p : q) p = {coordinate(), coordinate()};
    if (coin(rng) == 0) q[1].y = q[0].y;  // horizontal edges, whose test flips at one row
    if (coin(rng) == 0) q[3] = {q[2].x + short_edge(rng), q[2].y + short_edge(rng)};  // less than a pixel long
    const int width = size(rng), rows = size(rng);
    span::EdgeLines lines;
    lines.set(q, from, to, rows);
    std::array<span::EdgeWalk, 6> walk;
    for (int e = 0; e < 6; ++e) walk[e].start(q[from[e]], q[to[e]]);
    for (int r = 0; r < rows; ++r)
      for (int e = 0; e < 6; ++e) {
        const SnappedPoint a = q[from[e]], b = q[to[e]];
        if (a.x != b.x || a.y != b.y) {  // a degenerate edge bounds no face
          const double line = std::ceil((lines.a[e] + r * lines.b[e]) / lines.d[e]);
          const int bound = static_cast<int>(std::clamp(line, 0.0, double(width)));
          ASSERT_EQ(bound, walk[e].bound(width)) << "trial " << trial << ", edge " << e << ", row " << r;
          ++compared;
          horizontal += a.y == b.y;
        }
        walk[e].next_row();
      }
  }
  EXPECT_GT(compared, 100000);
  EXPECT_GT(horizontal, 1000);
}

}  // namespace
}  // namespace strata
