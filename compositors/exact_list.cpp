#include "compositors/exact_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace strata {

ExactTable::ExactTable(const TransferFunction& tf, double rmin, double rscale)
    : points(tf), regions(points.size() + 1), stride(std::max<std::size_t>(16, points.size() + 1)), range_min(rmin),
      range_scale(rscale) {
  const std::size_t n = points.size();
  auto at = [&](std::size_t k) { return std::array<double, 4>{points.r[k], points.g[k], points.b[k], points.tau[k]}; };
  table.assign(columns * stride, 0.0);
  double* col = table.data();
  for (std::size_t g = 0; g < regions; ++g) {
    // The ends hold the end points' values (start 0, slope 0); region g between points g − 1 and g
    // starts with point g − 1's.
    const std::size_t k = g == 0 ? 0 : g - 1;
    const bool inner = g > 0 && g < n;
    col[start * stride + g] = inner ? points.s[k] : 0.0;
    const double width = inner ? points.s[g] - points.s[k] : 0.0;
    for (int c = 0; c < 4; ++c) {
      col[(value + c) * stride + g] = at(k)[c];
      // A zero-width region (a jump) is never selected: the lookup counts both of its points at once.
      col[(slope + c) * stride + g] = width > 0.0 ? (at(g)[c] - at(k)[c]) / width : 0.0;
    }
  }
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
  STRATA_LANES static void store(double* p, D v) { std::memcpy(p, &v, sizeof v); }
  STRATA_LANES static D abs(D x) { return (D)((L)x & std::numeric_limits<std::int64_t>::max()); }
  STRATA_LANES static D min(D a, D b) { return a < b ? a : b; }
  STRATA_LANES static D max(D a, D b) { return a < b ? b : a; }
  STRATA_LANES static bool any(L m) {
    std::int64_t lanes[W];
    std::memcpy(lanes, &m, sizeof m);
    std::int64_t any = 0;
    for (int i = 0; i < W; ++i) any |= lanes[i];
    return any != 0;
  }
  // Correctly rounded, so any instruction set gives the same bits.
  STRATA_LANES static D sqrt(D x) {
    double lanes[W];
    std::memcpy(lanes, &x, sizeof x);
    for (int i = 0; i < W; ++i) lanes[i] = __builtin_sqrt(lanes[i]);
    return load(lanes);
  }
  // The smallest integer at or above x, for 0 ≤ x ≤ 2^51: x rounded to an integer by the added constant,
  // then one up where that went down.
  STRATA_LANES static D ceil(D x) {
    constexpr double round = 0x1.8p52;
    const D r = (x + round) - round;
    return r < x ? r + 1.0 : r;
  }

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

  // psi_gl in lanes: Ψ(p, q) = ∫₀¹ e^(−(p·x + q·x²)) dx by 4-point Gauss–Legendre on m sub-intervals over
  // which the optical depth grows by at most ~1 (m ≤ 32), cut where it reaches 16. Each lane sums its own
  // m sub-intervals in order, whatever its neighbours' m, so its value is its own. Only lanes in `wanted`
  // set the number of rounds (the others' values are not used).
  STRATA_LANES static D psi(D p, D q, L wanted) {
    constexpr double cutoff = 16.0;
    static constexpr double node[4] = {0.0694318442029737, 0.3300094782075719, 0.6699905217924281, 0.9305681557970263};
    static constexpr double weight[4] = {0.1739274225687269, 0.3260725774312731, 0.3260725774312731, 0.1739274225687269};
    const D t1 = p + q;
    const D xmax = t1 > cutoff ? 2.0 * cutoff / (p + sqrt(max(p * p + 4.0 * cutoff * q, D{}))) : splat(1.0);
    const D slope = max(p, p + 2.0 * q * xmax);
    const D m = max(ceil(min(slope * xmax, splat(32.0))), splat(1.0));
    const D h = xmax / m;
    double rounds[W];
    const D counted = wanted ? m : D{};
    std::memcpy(rounds, &counted, sizeof counted);
    const double most = *std::max_element(rounds, rounds + W);
    D sum{};
    for (double j = 0.0; j < most; j += 1.0) {
      const L live = j < m;
      for (int k = 0; k < 4; ++k) {
        const D x = (j + node[k]) * h;
        const D e = exp_nonpositive(-(p * x + q * x * x));
        sum = live ? sum + weight[k] * e : sum;
      }
    }
    return sum * h;
  }
};

// Where the lanes' segments or pieces lie in the transfer function: the start, values and slopes of the
// region each is in.
template <int W>
struct RegionLanes {
  using D = typename Lanes<W>::D;
  D start, value[4], slope[4];
};

// Region `region[i]` for each lane i.
template <int W>
STRATA_LANES RegionLanes<W> look_up(const ExactTable& t, typename Lanes<W>::L region) {
  using V = Lanes<W>;
  RegionLanes<W> out;
  typename V::D* column[ExactTable::columns] = {&out.start,    &out.value[0], &out.value[1], &out.value[2], &out.value[3],
                                                &out.slope[0], &out.slope[1], &out.slope[2], &out.slope[3]};
  if constexpr (W == 8) {
    // Sixteen regions in two registers: each lane's is one permute (vpermt2pd).
    if (t.regions <= 16) {
      for (int c = 0; c < ExactTable::columns; ++c)
        *column[c] = __builtin_shuffle(V::load(t.column(c)), V::load(t.column(c) + 8), (typename V::U)region);
      return out;
    }
  }
  std::int64_t index[W];
  std::memcpy(index, &region, sizeof region);
  for (int c = 0; c < ExactTable::columns; ++c) {
    alignas(64) double lanes[W];
    const double* col = t.column(c);
    for (int i = 0; i < W; ++i) lanes[i] = col[index[i]];
    *column[c] = V::load(lanes);
  }
  return out;
}

// The light of W pieces, each inside one region of the transfer function: entry and exit scalar
// (normalised), world length; premultiplied r, g, b and the opacity. Returns the lanes whose piece is
// thick with a changing colour, which need Ψ by quadrature: with `Quadrature` their light includes it,
// without, it does not, and the caller integrates them again with it. Lanes marked `unused` (segments to
// be cut into pieces) get values that are not read, and are never returned.
template <int W, bool Quadrature>
STRATA_LANES typename Lanes<W>::L piece_light(typename Lanes<W>::D u0, typename Lanes<W>::D u1, typename Lanes<W>::D len,
                                              const RegionLanes<W>& g, typename Lanes<W>::L unused,
                                              typename Lanes<W>::D light[4]) {
  using V = Lanes<W>;
  using D = typename V::D;
  using L = typename V::L;
  const D from0 = u0 - g.start, from1 = u1 - g.start;
  D a[4], z[4];
  for (int c = 0; c < 4; ++c) a[c] = g.value[c] + from0 * g.slope[c], z[c] = g.value[c] + from1 * g.slope[c];
  const D p = a[3] * len, q = 0.5 * (z[3] - a[3]) * len, t1 = p + q;
  // Optical depths past 80 leave e^−80 of the light behind, far below float; the clamp keeps the
  // polynomial in range and the products normal.
  const D gone = V::exp_nonpositive(-(t1 < 80.0 ? t1 : V::splat(80.0)));
  const D opacity = t1 < 1e-2 ? t1 * (1.0 - t1 * (0.5 - t1 * (1.0 / 6))) : 1.0 - gone;
  const L thin = t1 <= 0.1;
  D tail = thin ? thin_tail(p, q) : D{};
  const D change = V::abs(z[0] - a[0]) + V::abs(z[1] - a[1]) + V::abs(z[2] - a[2]);
  const L graded = thin ? L{} : unused ? L{} : change != 0.0;
  if constexpr (Quadrature)
    if (V::any(graded)) tail = graded ? V::psi(p, q, graded) - gone : tail;
  for (int c = 0; c < 3; ++c) light[c] = a[c] * opacity + (z[c] - a[c]) * tail;
  light[3] = opacity;
  return graded;
}

// A run's pieces: of segments cut at control points, and segments that need Ψ by quadrature as one piece
// each, in list order, each segment's back to front.
struct Pieces {
  std::vector<double> front, back, length;
  std::vector<std::int64_t> region;
  std::size_t size = 0;
  void clear() { size = 0; }
  void push(double f, double b, double l, std::int64_t g) {
    if (size == front.size()) {
      const std::size_t n = std::max<std::size_t>(64, 2 * size);
      front.resize(n), back.resize(n), length.resize(n), region.resize(n);
    }
    front[size] = f, back[size] = b, length[size] = l, region[size] = g;
    ++size;
  }
};

// Cuts a segment from scalar u0 (entry) to u1 (exit), of world length len, at the control points strictly
// inside it (points a … b − 1: a is the number at or below its lower end, b the number below its upper end),
// and appends its pieces back to front. The piece in region i spans points i − 1 to i, bounded by the
// segment's ends; the two points of a jump bound a piece of no length, which is left out.
void cut(const ExactTable& t, double u0, double u1, double len, std::size_t a, std::size_t b, Pieces& out) {
  const double* s = t.points.s.data();
  const bool rising = u1 > u0;
  const double lo = rising ? u0 : u1, hi = rising ? u1 : u0, per_unit = len / (hi - lo);
  auto piece = [&](std::size_t i) {
    const double lower = i == a ? lo : s[i - 1], upper = i == b ? hi : s[i];
    if (!(upper > lower)) return;
    out.push(rising ? lower : upper, rising ? upper : lower, (upper - lower) * per_unit, static_cast<std::int64_t>(i));
  };
  if (rising)
    for (std::size_t i = b + 1; i-- > a;) piece(i);
  else
    for (std::size_t i = a; i <= b; ++i) piece(i);
}

// Segments are taken in runs of kRun, the front one first: a run's pieces are integrated together
// (filling the lanes), then its light added front to back, each segment's (or piece's) attenuated by the
// transmittance of all in front of it. The runs' bounds depend on the list alone, so every width stops at
// the same place once what is left to see is below kSeen: the runs behind it would add less than that.
constexpr std::size_t kRun = 64;
constexpr double kSeen = 0x1p-40;

// Comparisons are used only to choose between vectors (GCC makes those blends); combined as integer masks
// GCC 12 turns them into lane-by-lane scalar code.
template <int W>
STRATA_LANES glm::dvec4 composite_lanes(const ExactTable& t, std::span<const Segment> l) {
  using V = Lanes<W>;
  using D = typename V::D;
  using L = typename V::L;
  const std::size_t points = t.points.size();
  thread_local Pieces pieces;
  thread_local std::vector<double> pieces_light;
  // Per segment of a run: its light, and what the pieces need: entry and exit scalar, world length,
  // points at or below its lower end and below its upper end, region, whether Ψ takes quadrature.
  alignas(64) double light[4][kRun + W], piece_light_of[4][W], entry[kRun + W], exit[kRun + W], world[kRun + W];
  alignas(64) std::int64_t from[kRun + W], to[kRun + W], in[kRun + W], quadrature[kRun + W];
  std::uint32_t pieces_end[kRun];
  double acc[4] = {0.0, 0.0, 0.0, 0.0}, through = 1.0;
  for (std::size_t front = l.size(); front > 0 && through >= kSeen;) {
    const std::size_t count = std::min(kRun, front), run = front - count;
    front = run;
    pieces.clear();
    for (std::size_t b = 0; b < count; b += W) {
      const std::size_t m = std::min<std::size_t>(W, count - b);
      alignas(64) double front[W], back[W], length[W];
      for (std::size_t i = 0; i < W; ++i) {
        const Segment& s = l[run + b + std::min(i, m - 1)];  // a short block's spare lanes repeat its last segment
        front[i] = s.s_front, back[i] = s.s_back, length[i] = s.length;
      }
      const D u0 = (V::load(front) - t.range_min) * t.range_scale, u1 = (V::load(back) - t.range_min) * t.range_scale;
      const D lo = u0 < u1 ? u0 : u1, hi = u0 < u1 ? u1 : u0, mid = (u0 + u1) * 0.5;
      // A control point strictly inside the segment cuts it (the reference's test): there are more points
      // below hi than at or below lo. Otherwise its region is the number of points at or below its middle.
      // Up to eight points, the region's values are chosen as the points are counted; beyond, looked up.
      L below_hi{}, up_to_lo{}, region{};
      RegionLanes<W> g;
      if (points <= 8) {
        g.start = V::splat(t.column(ExactTable::start)[0]);
        for (int c = 0; c < 4; ++c)
          g.value[c] = V::splat(t.column(ExactTable::value + c)[0]), g.slope[c] = V::splat(t.column(ExactTable::slope + c)[0]);
        for (std::size_t j = 0; j < points; ++j) {
          const D s = V::splat(t.points.s[j]);
          below_hi -= s < hi, up_to_lo -= s <= lo, region -= mid >= s;
          g.start = mid >= s ? V::splat(t.column(ExactTable::start)[j + 1]) : g.start;
          for (int c = 0; c < 4; ++c) {
            g.value[c] = mid >= s ? V::splat(t.column(ExactTable::value + c)[j + 1]) : g.value[c];
            g.slope[c] = mid >= s ? V::splat(t.column(ExactTable::slope + c)[j + 1]) : g.slope[c];
          }
        }
      } else {
        for (std::size_t j = 0; j < points; ++j) {
          const D s = V::splat(t.points.s[j]);
          below_hi -= s < hi, up_to_lo -= s <= lo, region -= mid >= s;
        }
        g = look_up<W>(t, region);
      }
      // Segments to cut, and those whose Ψ takes quadrature, go through the lanes again as pieces, after
      // this loop: with no call in it, nothing it holds in registers has to be saved around one.
      const L crossing = below_hi > up_to_lo;
      D y[4];
      const L graded = piece_light<W, false>(u0, u1, V::load(length), g, crossing, y);
      for (int c = 0; c < 4; ++c) V::store(light[c] + b, y[c]);
      V::store(entry + b, u0), V::store(exit + b, u1), V::store(world + b, V::load(length));
      std::memcpy(from + b, &up_to_lo, sizeof up_to_lo);
      std::memcpy(to + b, &below_hi, sizeof below_hi);
      std::memcpy(in + b, &region, sizeof region);
      std::memcpy(quadrature + b, &graded, sizeof graded);
    }
    for (std::size_t k = 0; k < count; ++k) {
      if (to[k] > from[k]) cut(t, entry[k], exit[k], world[k], std::size_t(from[k]), std::size_t(to[k]), pieces);
      else if (quadrature[k]) pieces.push(entry[k], exit[k], world[k], in[k]);
      pieces_end[k] = static_cast<std::uint32_t>(pieces.size);
    }
    // The run's pieces, W at a time; the spare lanes of the last block repeat its last piece.
    const std::size_t run_pieces = pieces.size;
    for (std::size_t i = run_pieces; run_pieces > 0 && i % W != 0; ++i)
      pieces.push(pieces.front[run_pieces - 1], pieces.back[run_pieces - 1], pieces.length[run_pieces - 1], pieces.region[run_pieces - 1]);
    if (pieces_light.size() < 4 * pieces.size) pieces_light.resize(4 * pieces.size);
    for (std::size_t b = 0; b < run_pieces; b += W) {
      L region;
      std::memcpy(&region, pieces.region.data() + b, sizeof region);
      D y[4];
      piece_light<W, true>(V::load(pieces.front.data() + b), V::load(pieces.back.data() + b), V::load(pieces.length.data() + b),
                           look_up<W>(t, region), L{}, y);
      for (int c = 0; c < 4; ++c) V::store(piece_light_of[c], y[c]);
      for (std::size_t i = 0; i < W; ++i)
        for (int c = 0; c < 4; ++c) pieces_light[4 * (b + i) + c] = piece_light_of[c][i];
    }
    // Front to back: a cut segment's pieces were emitted back to front.
    for (std::size_t k = count; k-- > 0 && through >= kSeen;) {
      const std::size_t first = k == 0 ? 0 : pieces_end[k - 1];
      if (pieces_end[k] == first) {
        for (int c = 0; c < 4; ++c) acc[c] += light[c][k] * through;
        through *= 1.0 - light[3][k];
        continue;
      }
      for (std::size_t n = pieces_end[k]; n-- > first;) {
        const double* y = pieces_light.data() + 4 * n;
        for (int c = 0; c < 4; ++c) acc[c] += y[c] * through;
        through *= 1.0 - y[3];
      }
    }
  }
  return {acc[0], acc[1], acc[2], acc[3]};
}

// One copy of the kernel per instruction set; -ffp-contract=off (CMakeLists.txt) makes them round alike.
[[gnu::target("avx512f,avx512dq,avx512vl")]] glm::dvec4 composite_avx512(const ExactTable& t, std::span<const Segment> l) {
  return composite_lanes<8>(t, l);
}
[[gnu::target("avx2")]] glm::dvec4 composite_avx2(const ExactTable& t, std::span<const Segment> l) {
  return composite_lanes<4>(t, l);
}
glm::dvec4 composite_portable(const ExactTable& t, std::span<const Segment> l) { return composite_lanes<2>(t, l); }

}  // namespace

LaneSet best_lane_set() {
  static const LaneSet best = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                                      __builtin_cpu_supports("avx512vl")
                                  ? LaneSet::avx512
                              : __builtin_cpu_supports("avx2") ? LaneSet::avx2
                                                               : LaneSet::portable;
  return best;
}

glm::dvec4 composite_exact_unrounded(const ExactTable& t, std::span<const Segment> sorted, LaneSet lanes) {
  switch (lanes) {
    case LaneSet::avx512: return composite_avx512(t, sorted);
    case LaneSet::avx2: return composite_avx2(t, sorted);
    case LaneSet::portable: break;
  }
  return composite_portable(t, sorted);
}

glm::vec4 composite_exact(const ExactTable& t, std::span<const Segment> sorted, LaneSet lanes) {
  return glm::vec4(composite_exact_unrounded(t, sorted, lanes));
}

}  // namespace strata
