#include "compositors/exact_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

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

#define STRATA_LANES [[gnu::always_inline]] inline

// W doubles in one native register: 8 with AVX-512, 4 with AVX2, 2 with SSE2 (GCC splits wider vectors
// through memory). Each segment's arithmetic is the same in any lane and the list is summed in order, so
// every width gives the same bits.
template <int W>
struct Lanes {
  // typedef, not using: GCC drops a dependent vector_size from an alias declaration.
  typedef double D __attribute__((vector_size(8 * W)));
  typedef std::int64_t L __attribute__((vector_size(8 * W)));
  typedef std::uint64_t U __attribute__((vector_size(8 * W)));
  static_assert(sizeof(D) == 8 * W);

  STRATA_LANES static D splat(double x) { return D{} + x; }
  STRATA_LANES static D load(const double* p) {
    D v;
    std::memcpy(&v, p, sizeof v);
    return v;
  }
  STRATA_LANES static D abs(D x) { return (D)((L)x & std::numeric_limits<std::int64_t>::max()); }

  // e^x for x in [−80, 0], to a few ulps: x = k·ln 2 + r with |r| ≤ ln 2 / 2 (Cody–Waite, ln 2 in two parts
  // so k·ln2_hi is exact), e^r by its Taylor polynomial to r¹² (remainder below 2e−16) in Estrin's scheme
  // (four rounds deep instead of twelve), 2^k put in the exponent bits. Only IEEE operations.
  STRATA_LANES static D exp_nonpositive(D x) {
    constexpr double round = 0x1.8p52;  // adding it rounds to an integer, which lands in the low bits
    const D y = x * 1.4426950408889634 + round;
    const D k = y - round;
    const D r = (x - k * 6.93147180369123816490e-01) - k * 1.90821492927058770002e-10;
    const D r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
    const D p01 = 1.0 + r, p23 = 1.0 / 2 + r * (1.0 / 6), p45 = 1.0 / 24 + r * (1.0 / 120),
            p67 = 1.0 / 720 + r * (1.0 / 5040), p89 = 1.0 / 40320 + r * (1.0 / 362880),
            pab = 1.0 / 3628800 + r * (1.0 / 39916800);
    const D p03 = p01 + r2 * p23, p47 = p45 + r2 * p67, p8b = p89 + r2 * pab;
    const D p = (p03 + r4 * p47) + r8 * (p8b + r4 * (1.0 / 479001600));
    const U two_k = ((U)y + 1023u) << 52;
    return p * (D)two_k;
  }
};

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

// Comparisons are used only to choose between vectors (GCC makes those blends); combined as integer masks
// GCC 12 turns them into lane-by-lane scalar code.
template <int W>
STRATA_LANES glm::vec4 composite_lanes(const ExactTable& t, std::span<const Segment> l) {
  using V = Lanes<W>;
  using D = typename V::D;
  using L = typename V::L;
  const std::size_t points = t.points.size();
  double acc[4] = {0.0, 0.0, 0.0, 0.0};
  for (std::size_t b = 0; b < l.size(); b += W) {
    const std::size_t m = std::min<std::size_t>(W, l.size() - b);
    alignas(64) double front[W], back[W], length[W];
    for (std::size_t i = 0; i < W; ++i) {
      const Segment& s = l[b + std::min(i, m - 1)];  // a short block's spare lanes repeat its last segment
      front[i] = s.s_front, back[i] = s.s_back, length[i] = s.length;
    }
    const D u0 = (V::load(front) - t.range_min) * t.range_scale, u1 = (V::load(back) - t.range_min) * t.range_scale;
    const D lo = u0 < u1 ? u0 : u1, hi = u0 < u1 ? u1 : u0, mid = (u0 + u1) * 0.5;
    // A control point strictly inside the segment splits it (the reference's test): there are more points
    // below hi than at or below lo. Otherwise the region holding it is the number of points at or below
    // its middle. Up to eight points, the region's values are chosen as the points are counted; beyond,
    // read per lane.
    L below_hi{}, up_to_lo{};
    D start, value[4], slope[4];
    if (points <= 8) {
      start = V::splat(t.regions[0].s);
      for (int c = 0; c < 4; ++c) value[c] = V::splat(t.regions[0].value[c]), slope[c] = V::splat(t.regions[0].slope[c]);
      for (std::size_t j = 0; j < points; ++j) {
        const D s = V::splat(t.points.s[j]);
        below_hi -= s < hi, up_to_lo -= s <= lo;
        const ExactTable::Region& g = t.regions[j + 1];
        start = mid >= s ? V::splat(g.s) : start;
        for (int c = 0; c < 4; ++c)
          value[c] = mid >= s ? V::splat(g.value[c]) : value[c], slope[c] = mid >= s ? V::splat(g.slope[c]) : slope[c];
      }
    } else {
      L region{};
      for (std::size_t j = 0; j < points; ++j) {
        const D s = V::splat(t.points.s[j]);
        below_hi -= s < hi, up_to_lo -= s <= lo, region -= mid >= s;
      }
      alignas(64) double lane_start[W], lane_value[4][W], lane_slope[4][W];
      for (int i = 0; i < W; ++i) {
        const ExactTable::Region& g = t.regions[region[i]];
        lane_start[i] = g.s;
        for (int c = 0; c < 4; ++c) lane_value[c][i] = g.value[c], lane_slope[c][i] = g.slope[c];
      }
      start = V::load(lane_start);
      for (int c = 0; c < 4; ++c) value[c] = V::load(lane_value[c]), slope[c] = V::load(lane_slope[c]);
    }
    const D from0 = u0 - start, from1 = u1 - start;
    D a[4], z[4];
    for (int c = 0; c < 4; ++c) a[c] = value[c] + from0 * slope[c], z[c] = value[c] + from1 * slope[c];
    const D len = V::load(length);
    const D p = a[3] * len, q = 0.5 * (z[3] - a[3]) * len, t1 = p + q;
    // Optical depths past 80 leave e^−80 of the light behind, far below float; the clamp keeps the
    // polynomial in range and the products normal.
    const D gone = V::exp_nonpositive(-(t1 < 80.0 ? t1 : V::splat(80.0)));
    const D opacity = t1 < 1e-2 ? t1 * (1.0 - t1 * (0.5 - t1 * (1.0 / 6))) : 1.0 - gone;
    const D tail = t1 <= 0.1 ? thin_tail(p, q) : D{};
    // Nonzero in the lanes the reference integrates: those crossing a control point, and thick pieces
    // whose colour changes (Ψ by quadrature).
    const D change = V::abs(z[0] - a[0]) + V::abs(z[1] - a[1]) + V::abs(z[2] - a[2]);
    const D reference = (t1 <= 0.1 ? D{} : change) + (below_hi > up_to_lo ? V::splat(1.0) : D{});
    alignas(64) double light[4][W], to_reference[W];
    for (int c = 0; c < 3; ++c) {
      const D x = a[c] * opacity + (z[c] - a[c]) * tail;
      std::memcpy(light[c], &x, sizeof x);
    }
    std::memcpy(light[3], &opacity, sizeof opacity);
    std::memcpy(to_reference, &reference, sizeof reference);
    for (std::size_t i = 0; i < m; ++i) {
      if (to_reference[i] != 0.0) {
        const Light y = exact_segment(t, l[b + i]);
        light[0][i] = y.r, light[1][i] = y.g, light[2][i] = y.b, light[3][i] = y.alpha;
      }
      const double keep = 1.0 - light[3][i];
      for (int c = 0; c < 4; ++c) acc[c] = light[c][i] + acc[c] * keep;
    }
  }
  return glm::vec4(float(acc[0]), float(acc[1]), float(acc[2]), float(acc[3]));
}

// One copy of the kernel per instruction set; -ffp-contract=off (CMakeLists.txt) makes them round alike.
[[gnu::target("avx512f,avx512dq,avx512vl")]] glm::vec4 composite_avx512(const ExactTable& t, std::span<const Segment> l) {
  return composite_lanes<8>(t, l);
}
[[gnu::target("avx2")]] glm::vec4 composite_avx2(const ExactTable& t, std::span<const Segment> l) {
  return composite_lanes<4>(t, l);
}
glm::vec4 composite_portable(const ExactTable& t, std::span<const Segment> l) { return composite_lanes<2>(t, l); }

}  // namespace

LaneSet best_lane_set() {
  static const LaneSet best = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                                      __builtin_cpu_supports("avx512vl")
                                  ? LaneSet::avx512
                              : __builtin_cpu_supports("avx2") ? LaneSet::avx2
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
