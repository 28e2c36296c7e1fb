#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "core/segment.hpp"

namespace strata {

// DESIGN.md's coverage rule, shared by every projector so that all of them cover the same pixels.
// Vertices are snapped to a 2^-24-pixel grid so that edge functions are exact integers (as GPU
// rasterisers snap to 1/256): a shared edge then evaluates bit-identically in every cell that holds it,
// and the top-left rule gives each pixel centre on it to exactly one of them. The grid is that fine so
// that the snap moves an edge by less than 1e-7 pixel: a pixel's segment comes from the faces its centre
// really lies in, and matches a 3-D ray cast to float precision. Pixel centre i lies at 2^24·i + 2^23.
constexpr int kSubpixelBits = 24;
constexpr int64_t kSubpixel = int64_t{1} << kSubpixelBits;

// Beyond ±2^30 pixels, snapped coordinates (2^54) and their edge products (2^111) would leave int64 and
// __int128.
constexpr double kMaxScreenCoordinate = 1073741824.0;

// std::llround's rounding (half away from zero), inline: the library call cost the projectors a few
// percent, as each visit of a cell snaps its four vertices. Below 2^52, v − trunc(v) is exact.
inline int64_t snap(double pixel_coordinate) {
  const double v = pixel_coordinate * kSubpixel;
  if (!(std::fabs(v) < 4503599627370496.0)) return std::llround(v);
  const int64_t t = static_cast<int64_t>(v);
  const double f = v - static_cast<double>(t);
  return t + (f >= 0.5) - (f <= -0.5);
}
inline int64_t pixel_centre(int i) { return int64_t{i} * kSubpixel + kSubpixel / 2; }

// The pixels whose centres lie in [lo, hi] (snapped units), clamped to 0..size−1; empty when last < first.
struct PixelSpan {
  int first, last;
};
inline PixelSpan centres_within(int64_t lo, int64_t hi, int size) {
  auto floor_div = [](int64_t a, int64_t b) { return a / b - ((a % b != 0) && ((a < 0) != (b < 0))); };
  const int64_t first = -floor_div(-(lo - kSubpixel / 2), kSubpixel);  // ceil
  const int64_t last = floor_div(hi - kSubpixel / 2, kSubpixel);
  return {static_cast<int>(std::max<int64_t>(first, 0)), static_cast<int>(std::min<int64_t>(last, size - 1))};
}

struct SnappedPoint {
  int64_t x, y;
};

// Twice the signed area of (a, b, c) in snapped units, exactly: positive when (a, b, c) turns from
// +x towards +y.
inline __int128 orient2d(SnappedPoint a, SnappedPoint b, SnappedPoint c) {
  return static_cast<__int128>(b.x - a.x) * (c.y - a.y) - static_cast<__int128>(b.y - a.y) * (c.x - a.x);
}

// Whether pixel centre q lies on the inner side of edge a→b, where `orientation` (+1 or −1) is the sign
// orient2d(a, b, ·) takes inside the triangle. On the edge itself the top-left rule decides: the edge
// owns the point when the triangle lies to its right, or below a horizontal edge (y grows downwards),
// which is the same as nudging q by (ε, ε²). The two triangles sharing an edge see opposite inward
// normals, so exactly one of them owns the point. Callers pass a and b in one canonical order for every
// cell sharing the edge, so the product is bit-identical wherever the edge is evaluated.
inline bool inside_edge(SnappedPoint a, SnappedPoint b, SnappedPoint q, int orientation) {
  const __int128 e = orient2d(a, b, q) * orientation;
  if (e != 0) return e > 0;
  const int64_t nx = -(b.y - a.y) * orientation, ny = (b.x - a.x) * orientation;
  return nx > 0 || (nx == 0 && ny > 0);
}

// Throws Error when cell c's projection reaches beyond the exact arithmetic's range.
void check_screen_range(std::size_t cell, double xmin, double xmax, double ymin, double ymax);
// The error of a cell found beyond it (where the check ran on a device).
[[noreturn]] void throw_far_cell(std::size_t cell);

// The segment between depths `back` and `front` (back ≥ front); adding 0 turns −0 into +0, so equal
// segments are equal bit for bit.
inline Segment make_segment(double back, double front, double s_front, double s_back) {
  return {static_cast<float>(back) + 0.0f, static_cast<float>(back - front) + 0.0f, static_cast<float>(s_front) + 0.0f,
          static_cast<float>(s_back) + 0.0f};
}

}  // namespace strata
