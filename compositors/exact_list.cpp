#include "exact_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace strata {

ExactTable::ExactTable(const TransferFunction& tf, double rmin, double rscale)
    : points(tf), range_min(rmin), range_scale(rscale) {
  const std::size_t n = points.size();
  auto at = [&](std::size_t k) { return std::array<double, 4>{points.r[k], points.g[k], points.b[k], points.tau[k]}; };
  auto constant = [&](std::size_t k) {
    Region g{0.0, {}, {}};
    std::ranges::copy(at(k), g.value);
    return g;
  };
  regions.push_back(constant(0));
  for (std::size_t k = 1; k < n; ++k) {
    Region g = constant(k - 1);
    g.s = points.s[k - 1];
    const double width = points.s[k] - points.s[k - 1];
    // A zero-width region (a jump) is never selected: the lookup counts both of its points at once.
    for (int c = 0; c < 4; ++c) g.slope[c] = width > 0.0 ? (at(k)[c] - at(k - 1)[c]) / width : 0.0;
    regions.push_back(g);
  }
  regions.push_back(constant(n - 1));
}

namespace {

constexpr int kLanes = 8;
using Vd = double __attribute__((vector_size(8 * kLanes)));
using Vl = std::int64_t __attribute__((vector_size(8 * kLanes)));
using Vu = std::uint64_t __attribute__((vector_size(8 * kLanes)));

#define STRATA_LANES [[gnu::always_inline]] inline

STRATA_LANES Vd splat(double x) { return Vd{} + x; }
STRATA_LANES Vd load(const double* p) {
  Vd v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
STRATA_LANES Vd select(Vl m, Vd a, Vd b) { return m ? a : b; }

// e^x for x in [−80, 0], to a few ulps: x = k·ln 2 + r with |r| ≤ ln 2 / 2 (Cody–Waite, ln 2 in two parts so
// k·ln2_hi is exact), e^r by its Taylor polynomial to r¹² (remainder below 2e−16), 2^k put in the exponent
// bits. Only IEEE operations, so every instruction set gives the same bits.
STRATA_LANES Vd exp_nonpositive(Vd x) {
  constexpr double round = 0x1.8p52;  // adding it rounds to an integer, which lands in the low bits
  const Vd y = x * 1.4426950408889634 + round;
  const Vd k = y - round;
  const Vd r = (x - k * 6.93147180369123816490e-01) - k * 1.90821492927058770002e-10;
  static constexpr double inverse_factorial[13] = {1.0,
                                                   1.0,
                                                   1.0 / 2,
                                                   1.0 / 6,
                                                   1.0 / 24,
                                                   1.0 / 120,
                                                   1.0 / 720,
                                                   1.0 / 5040,
                                                   1.0 / 40320,
                                                   1.0 / 362880,
                                                   1.0 / 3628800,
                                                   1.0 / 39916800,
                                                   1.0 / 479001600};
  Vd p = splat(inverse_factorial[12]);
  for (int i = 11; i >= 0; --i) p = p * r + inverse_factorial[i];
  const Vu two_k = ((Vu)y + 1023u) << 52;
  return p * (Vd)two_k;
}

struct Light {
  double r, g, b, alpha;
};

// The reference integration of one segment, for the lanes the vector path does not cover.
Light exact_segment(const ExactTable& t, const Segment& s) {
  const SegmentResult r = piecewise_segment(t.points, (s.s_front - t.range_min) * t.range_scale,
                                            (s.s_back - t.range_min) * t.range_scale, s.length,
                                            [](double p, double q) { return psi_gl<double>(p, q); });
  const double alpha = r.depth < 1e-2 ? opacity_of(r.depth) : 1.0 - r.transmittance;
  return {r.colour.r, r.colour.g, r.colour.b, alpha};
}

STRATA_LANES glm::vec4 composite_lanes(const ExactTable& t, std::span<const Segment> l) {
  const std::size_t points = t.points.size();
  double acc[4] = {0.0, 0.0, 0.0, 0.0};
  for (std::size_t b = 0; b < l.size(); b += kLanes) {
    const std::size_t m = std::min<std::size_t>(kLanes, l.size() - b);
    alignas(64) double front[kLanes], back[kLanes], length[kLanes];
    for (std::size_t i = 0; i < kLanes; ++i) {
      const Segment& s = l[b + std::min(i, m - 1)];  // a short block's spare lanes repeat its last segment
      front[i] = s.s_front, back[i] = s.s_back, length[i] = s.length;
    }
    const Vd u0 = (load(front) - t.range_min) * t.range_scale, u1 = (load(back) - t.range_min) * t.range_scale;
    const Vl rising = u0 < u1;
    const Vd lo = select(rising, u0, u1), hi = select(rising, u1, u0), mid = (u0 + u1) * 0.5;
    // A control point strictly inside the segment splits it (the reference's test); otherwise the region
    // holding it is the number of points at or below its middle.
    Vl cross{}, region{};
    for (std::size_t j = 0; j < points; ++j) {
      const Vd s = splat(t.points.s[j]);
      cross |= (lo < s) & (s < hi);
      region -= mid >= s;
    }
    alignas(64) double start[kLanes], value[4][kLanes], slope[4][kLanes];
    for (int i = 0; i < kLanes; ++i) {
      const ExactTable::Region& g = t.regions[region[i]];
      start[i] = g.s;
      for (int c = 0; c < 4; ++c) value[c][i] = g.value[c], slope[c][i] = g.slope[c];
    }
    const Vd from0 = u0 - load(start), from1 = u1 - load(start);
    Vd a[4], z[4];
    for (int c = 0; c < 4; ++c) {
      a[c] = load(value[c]) + from0 * load(slope[c]);
      z[c] = load(value[c]) + from1 * load(slope[c]);
    }
    const Vd len = load(length);
    const Vd p = a[3] * len, q = 0.5 * (z[3] - a[3]) * len, t1 = p + q;
    // Optical depths past 80 leave e^−80 of the light behind, far below float; the clamp keeps the
    // polynomial in range and the products normal.
    const Vd gone = exp_nonpositive(-select(t1 < 80.0, t1, splat(80.0)));
    const Vd opacity = select(t1 < 1e-2, t1 * (1.0 - t1 * (0.5 - t1 * (1.0 / 6))), 1.0 - gone);
    const Vl thin = t1 <= 0.1;
    const Vl graded = (z[0] != a[0]) | (z[1] != a[1]) | (z[2] != a[2]);
    const Vd tail = select(thin, thin_tail(p, q), Vd{});
    alignas(64) double colour[3][kLanes], alpha[kLanes];
    for (int c = 0; c < 3; ++c) {
      const Vd light = a[c] * opacity + (z[c] - a[c]) * tail;
      std::memcpy(colour[c], &light, sizeof light);
    }
    std::memcpy(alpha, &opacity, sizeof opacity);
    const Vl scalar = cross | (graded & ~thin);
    for (std::size_t i = 0; i < m; ++i) {
      Light x{colour[0][i], colour[1][i], colour[2][i], alpha[i]};
      if (scalar[i]) x = exact_segment(t, l[b + i]);
      const double keep = 1.0 - x.alpha;
      acc[0] = x.r + acc[0] * keep, acc[1] = x.g + acc[1] * keep, acc[2] = x.b + acc[2] * keep;
      acc[3] = x.alpha + acc[3] * keep;
    }
  }
  return glm::vec4(float(acc[0]), float(acc[1]), float(acc[2]), float(acc[3]));
}

// One copy of the kernel per instruction set; -ffp-contract=off (CMakeLists.txt) makes them round alike.
[[gnu::target("avx512f")]] glm::vec4 composite_avx512(const ExactTable& t, std::span<const Segment> l) {
  return composite_lanes(t, l);
}
[[gnu::target("avx2")]] glm::vec4 composite_avx2(const ExactTable& t, std::span<const Segment> l) {
  return composite_lanes(t, l);
}
glm::vec4 composite_portable(const ExactTable& t, std::span<const Segment> l) { return composite_lanes(t, l); }

}  // namespace

LaneSet best_lane_set() {
  static const LaneSet best = __builtin_cpu_supports("avx512f") ? LaneSet::avx512
                              : __builtin_cpu_supports("avx2")  ? LaneSet::avx2
                                                                : LaneSet::portable;
  return best;
}

glm::vec4 composite_exact(const ExactTable& t, std::span<const Segment> sorted, LaneSet lanes) {
  switch (lanes) {
    case LaneSet::avx512: return composite_avx512(t, sorted);
    case LaneSet::avx2: return composite_avx2(t, sorted);
    case LaneSet::portable: break;
  }
  return composite_portable(t, sorted);
}

}  // namespace strata
