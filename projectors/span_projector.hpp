#pragma once
// The paper's SIMD rasteriser (§4.2), shared by the `sse` and `avx2` projectors, each of which
// instantiates it with its lane policy (and the halfspace kernels' fallback for large cells). The
// translation units are built for the baseline ISA: a cell's kernel is
// inlined into the policy's `run`, the one function compiled for its instruction set (gnu::target), so
// nothing the linker merges across units (inline functions and templates from this file, glm or the
// standard library) carries AVX2 instructions into code that runs on a CPU without them.
//
// Per cell: project the 4 vertices, reject the cell if its box misses the image, classify the faces by
// the sign of their snapped area, then scanline by scanline: rasterise the faces of one orientation into
// the buffer B of (depth, scalar) fragments and the faces of the other against it, W pixels per step, the
// last step masked to the effective count (the paper's nb_f), values pre-stepped from row to row. Span
// ends are exact: each edge's first covered pixel on a row is the ceiling of an exact rational, computed
// for every row at once from the edge's line (EdgeLines: one double division per edge and row, exact
// once the subpixel scale is divided out; huge cells walk their edges in __int128), so coverage is bit for
// bit the scalar reference's top-left rule (coverage.hpp). The edges are rasterised once, in the count
// pass, which leaves each cell's face slots and each row's face spans in the bin's memo for the fill. The
// fill packs a cell's covered pixels row after row, so its combining steps are full even where rows are
// a few pixels long.
#include <immintrin.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>
#include <utility>
#include <vector>

#include "core/camera.hpp"
#include "core/mesh/mesh.hpp"
#include "core/projector.hpp"
#include "core/tile_layout.hpp"
#include "projectors/cell_projector.hpp"
#include "projectors/coverage.hpp"
#include "projectors/projection_driver.hpp"

namespace strata::span {

using i128 = __int128;

// floor(a / b) for b > 0, far cheaper in doubles than an integer division (the edge lines' horizontal
// edges and the huge cells' walks need it). For |a|, b < 2^51 the rounded quotient's floor is exact: a/b = m + r/b with 0 < r < b
// lies at least 1/b below m + 1, more than half an ulp of m + 1 since b·|m + 1| ≤ |a| + 2b < 2^53, so it
// cannot round up to m + 1 (and an exact m stays m).
template <class T>
T floor_div(T a, T b) {
  if constexpr (sizeof(T) == 8) {
    constexpr int64_t kExact = int64_t{1} << 51;
    if (a > -kExact && a < kExact && b < kExact)
      return static_cast<T>(__builtin_floor(static_cast<double>(a) / static_cast<double>(b)));
  }
  T q = a / b;
  if ((a % b != 0) && (a < 0)) --q;
  return q;
}

// One canonical edge (lower global vertex id first) of a huge cell walked down the rows in __int128: F(i)
// = C + G·i is the edge function at pixel centre i of the current row. Non-horizontal edges keep bound =
// ceil(−C/G), the first centre on the side where F·sign(G) ≥ 0, as Q·g − R = n with 0 ≤ R < g; horizontal
// ones keep C itself. Coordinates are relative to an origin on a pixel centre's corner, which leaves every
// edge function's value unchanged (exact integers).
struct EdgeWalk {
  bool horizontal;
  int64_t dx;
  i128 C, K;    // horizontal: F on this row, and its step per row
  i128 g;       // |G|
  i128 Q, R;    // bound Q = ceil(n/g), n = Q·g − R with 0 ≤ R < g
  i128 KQ, KR;  // n's step per row, k' = KQ·g + KR with 0 ≤ KR < g

  void start(SnappedPoint a, SnappedPoint b) {
    dx = b.x - a.x;
    const int64_t dy = b.y - a.y;
    C = i128(dx) * (kSubpixel / 2 - a.y) - i128(dy) * (kSubpixel / 2 - a.x);
    K = i128(dx) * kSubpixel;
    horizontal = dy == 0;
    if (horizontal) return;
    const i128 G = -i128(dy) * kSubpixel;
    const int sign = G > 0 ? 1 : -1;
    g = G > 0 ? G : -G;
    const i128 n = sign > 0 ? -C : C;
    Q = -floor_div<i128>(-n, g);
    R = Q * g - n;
    const i128 k = sign > 0 ? -K : K;
    KQ = floor_div<i128>(k, g);
    KR = k - KQ * g;
  }
  // This row's bound clamped to [0, width]; for a horizontal edge 0 where its test holds (C > 0, or C = 0
  // with dx > 0: the top-left rule), width where it fails. A face on its − side is bounded by the same
  // value from above (for dx ≠ 0 its test fails exactly where the + one holds).
  int bound(int width) const {
    if (horizontal) return C > 0 || (C == 0 && dx > 0) ? 0 : width;
    return static_cast<int>(std::clamp<i128>(Q, 0, width));
  }
  void next_row() {
    if (horizontal) {
      C += K;
      return;
    }
    Q += KQ;
    R -= KR;
    if (R < 0) R += g, ++Q;
  }
};

// The byte-shuffle lane codes (0x0100 + 0x0202·t picks 16-bit bound lane t) that give face f's spans, for
// each set of its edges bounding it from below (bit k: edge kFaceEdges[f][k]; the others bound it from
// above): its lower bounds then lane 6 (0), its upper bounds then lane 7 (the width). A table, because which
// edges bound a face from below varies from cell to cell too irregularly for branches to predict.
constexpr uint64_t pick_code(int lane) { return static_cast<uint64_t>(0x0100 + 0x0202 * lane); }
struct SlotPicks {
  uint64_t lower[3], upper[3];
};
inline constexpr auto kSlotPicks = [] {
  std::array<std::array<SlotPicks, 8>, 4> t{};
  for (int f = 0; f < 4; ++f)
    for (int m = 0; m < 8; ++m) {
      SlotPicks& p = t[f][m];
      int nl = 0, nh = 0;
      for (int c = 0; c < 3; ++c) p.lower[c] = pick_code(6), p.upper[c] = pick_code(7);
      for (int k = 0; k < 3; ++k) (m >> k & 1 ? p.lower[nl++] : p.upper[nh++]) = pick_code(kFaceEdges[f][k]);
    }
  return t;
}();
// A slot no face fills: lower bound the width, upper bound 0, so no span survives.
inline constexpr SlotPicks kEmptySlot{{pick_code(7), pick_code(6), pick_code(6)}, {pick_code(6), pick_code(7), pick_code(7)}};

// ceil(n / (d·2^24)) = ceil(m / d) for d > 0, with m = floor(n / 2^24) + [n mod 2^24 ≠ 0]: for integers m,
// c·d and 0 ≤ ε < 1, c·d ≥ m + ε exactly when c·d ≥ m + [ε > 0]. Dividing out the subpixel scale leaves
// numbers small enough for exact double division (floor_div).
inline int64_t unscaled(int64_t n) { return (n >> kSubpixelBits) + ((n & (kSubpixel - 1)) != 0); }

// The edges of a cell within ±2^30 snapped units of its box, as lines of rows: on row r (0 at the box's
// first row) edge e bounds the spans at column ceil((a[e] + r·b[e]) / d[e]), clamped to the box. That is
// the edge walk's bound, computed for any row at once and exactly: |a + r·b| < 2^51 and d < 2^31, so the
// rounded quotient has the exact ceiling (floor_div's argument). A horizontal edge's test holds for whole
// rows, from or up to one row: its line falls from ≥ the box width to ≤ 0 there. Lanes 6 and 7 stand for
// no bound (0 and the box width), as does a degenerate edge (its faces cover nothing).
struct EdgeLines {
  static constexpr double kStep = 16384;  // above any box width (kMaxBin)
  alignas(32) double a[8], b[8], d[8];

  void set(const std::array<SnappedPoint, 4>& q, const std::array<int, 6>& from, const std::array<int, 6>& to,
           int rows) {
    for (int e = 0; e < 6; ++e) {
      const SnappedPoint p = q[from[e]], t = q[to[e]];
      const int64_t dx = t.x - p.x, dy = t.y - p.y;
      // F = C + G·i on row r, G = −dy·2^24, C stepping by dx·2^24 per row (as EdgeWalk).
      const int64_t C = dx * (kSubpixel / 2 - p.y) - dy * (kSubpixel / 2 - p.x);
      a[e] = 0, b[e] = 0, d[e] = 1;
      if (dy != 0) {
        // First centre where F·sign(G) ≥ 0: ceil(n / (|dy|·2^24)), n = −C·sign(G) + r·(−dx·sign(G))·2^24.
        a[e] = static_cast<double>(unscaled(dy < 0 ? -C : C));
        b[e] = static_cast<double>(dy < 0 ? -dx : dx);
        d[e] = static_cast<double>(dy < 0 ? -dy : dy);
      } else if (dx > 0) {
        // The test C + r·dx·2^24 ≥ 0 holds from row ceil(−C / (dx·2^24)).
        const int64_t from_row = std::clamp<int64_t>(-floor_div<int64_t>(-unscaled(-C), dx), -1, rows + 1);
        a[e] = static_cast<double>(from_row) * kStep, b[e] = -kStep;
      } else if (dx < 0) {
        // The test C + r·dx·2^24 > 0 holds up to row ceil(C / (|dx|·2^24)) − 1.
        const int64_t to_row = std::clamp<int64_t>(-floor_div<int64_t>(-unscaled(C), -dx) - 1, -2, rows);
        a[e] = -static_cast<double>(to_row) * kStep, b[e] = kStep;
      }
    }
    a[6] = -1, b[6] = 0, d[6] = 1;
    a[7] = kStep, b[7] = 0, d[7] = 1;
  }
};

struct Plane {
  double v0, vx, vy, x0, y0;  // v(x, y) = v0 + vx·(x − x0) + vy·(y − y0), pixel coordinates
  double at(double x, double y) const { return v0 + vx * (x - x0) + vy * (y - y0); }
};

// The depth and scalar planes of one face share its area, hence one division.
inline std::pair<Plane, Plane> planes(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& d, double sa, double sb,
                                      double sd) {
  const double inv = 1.0 / ((b.x - a.x) * (d.y - a.y) - (b.y - a.y) * (d.x - a.x));
  auto make = [&](double va, double vb, double vd) {
    return Plane{va, ((vb - va) * (d.y - a.y) - (vd - va) * (b.y - a.y)) * inv,
                 ((vd - va) * (b.x - a.x) - (vb - va) * (d.x - a.x)) * inv, a.x, a.y};
  };
  return {make(a.z, b.z, d.z), make(sa, sb, sd)};
}

// The planes of the faces in a cell's four slots (span::planes): depth and scalar at the first pixel
// centre of the cell's box and their steps per column and per row. The lane policies compute them (`L::
// face_planes`), each slot from the face its header names; values in an unused slot are never read.
struct FacePlanes {
  alignas(32) double z0[4], zx[4], zy[4], s0[4], sx[4], sy[4];
};
inline void face_planes(const std::array<glm::dvec3, 4>& p, const std::array<double, 4>& s, uint32_t slot_faces,
                        double x, double y, FacePlanes& out) {
  for (int k = 0; k < 4; ++k) {
    const auto& f = kFaces[slot_faces >> 2 * k & 3];
    const auto [z, v] = planes(p[f[0]], p[f[1]], p[f[2]], s[f[0]], s[f[1]], s[f[2]]);
    out.z0[k] = z.at(x, y), out.zx[k] = z.vx, out.zy[k] = z.vy;
    out.s0[k] = v.at(x, y), out.sx[k] = v.vx, out.sy[k] = v.vy;
  }
}

// How many packed pixels a cell's fill gathers before it combines them (more in a row wider than this).
constexpr int kPackedPixels = 1024;

struct Rows {
  PixelSpan xs, ys;
  int npos, nneg;
};

// The count pass leaves, per row of a cell, each face slot's span in the bin's memo, four words a row, so
// the fill walks no edge again: one word a span, its first local column in the high bits so that words
// order as their spans do, then one past its last, then the face's slot (Slot). An empty
// span is 0. The positive faces' words come first, right to left (the fill takes them in reverse), then
// zeros, then the negative faces' words left to right. Columns of a box clipped to its bin fit 13 bits.
constexpr int kSpanEndShift = 2, kSpanFirstShift = 15, kRowWords = 4, kWordBits = (1 << 28) - 1;
static_assert(kMaxBin < (1 << (kSpanFirstShift - kSpanEndShift)));

// One row's memo words from its bounds (8 × int16, the EdgeLines lanes): slot f's span is [max of its
// lower bounds, min of its upper bounds), each picked by a byte shuffle (pick[k] holds slot f's k-th lower
// bound in 16-bit lane f, its k-th upper bound in lane 4 + f; an unused slot takes width and 0, which no
// span survives). `positive` and `negative` select the slots' lanes. Returns the row's covered columns
// [first, end): the union of the spans, which those of either orientation tile. SSE4.1 is all either lane
// policy needs here; each inlines it in its own instruction set.
[[gnu::target("sse4.1")]] inline std::pair<int, int> row_words(__m128i bounds, const __m128i* pick, __m128i positive,
                                                              __m128i negative, int width, uint32_t* memo) {
  const __m128i p0 = _mm_shuffle_epi8(bounds, pick[0]), p1 = _mm_shuffle_epi8(bounds, pick[1]),
                p2 = _mm_shuffle_epi8(bounds, pick[2]);
  const __m128i first = _mm_cvtepi16_epi32(_mm_max_epi16(p0, _mm_max_epi16(p1, p2)));
  const __m128i end = _mm_cvtepi16_epi32(_mm_srli_si128(_mm_min_epi16(p0, _mm_min_epi16(p1, p2)), 8));
  const __m128i live = _mm_cmpgt_epi32(end, first);
  const __m128i word = _mm_and_si128(
      live, _mm_or_si128(_mm_or_si128(_mm_slli_epi32(first, kSpanFirstShift), _mm_slli_epi32(end, kSpanEndShift)),
                         _mm_setr_epi32(0, 1, 2, 3)));
  // One 4-lane network, (0,1)(2,3), (0,2)(1,3), (1,2), sorts keys that order the positive words descending
  // (complemented, dead ones last), then the unused slots, then the negative words ascending (dead first).
  const __m128i bits = _mm_set1_epi32(kWordBits);
  __m128i v = _mm_blendv_epi8(_mm_blendv_epi8(_mm_set1_epi32(1 << 30), _mm_or_si128(word, _mm_set1_epi32(INT32_MIN)), negative),
                              _mm_andnot_si128(word, bits), positive),
          t;
  t = _mm_shuffle_epi32(v, _MM_SHUFFLE(2, 3, 0, 1));
  v = _mm_blend_epi16(_mm_min_epu32(v, t), _mm_max_epu32(v, t), 0xCC);
  t = _mm_shuffle_epi32(v, _MM_SHUFFLE(1, 0, 3, 2));
  v = _mm_blend_epi16(_mm_min_epu32(v, t), _mm_max_epu32(v, t), 0xF0);
  t = _mm_shuffle_epi32(v, _MM_SHUFFLE(3, 1, 2, 0));
  v = _mm_blend_epi16(_mm_min_epu32(v, t), _mm_max_epu32(v, t), 0x30);
  // Sorted, the slots' kinds lie where they were: the positive ones first.
  _mm_storeu_si128(reinterpret_cast<__m128i*>(memo), _mm_and_si128(_mm_xor_si128(v, _mm_and_si128(positive, bits)), bits));
  __m128i lo = _mm_blendv_epi8(_mm_set1_epi32(width), first, live), hi = _mm_and_si128(end, live);
  lo = _mm_min_epi32(lo, _mm_shuffle_epi32(lo, _MM_SHUFFLE(1, 0, 3, 2)));
  hi = _mm_max_epi32(hi, _mm_shuffle_epi32(hi, _MM_SHUFFLE(1, 0, 3, 2)));
  lo = _mm_min_epi32(lo, _mm_shuffle_epi32(lo, _MM_SHUFFLE(2, 3, 0, 1)));
  hi = _mm_max_epi32(hi, _mm_shuffle_epi32(hi, _MM_SHUFFLE(2, 3, 0, 1)));
  return {_mm_cvtsi128_si32(lo), _mm_cvtsi128_si32(hi)};
}

// Four segments (one a lane, transposed) to the lists list[0, n), 1 ≤ n ≤ 4, each list's cursor advanced.
// A dead lane takes lane 0's list: its cursor update repeats lane 0's, and its store lands in lane 0's slot
// before lane 0's does (lanes go from 3 down). Four stores whatever n is, where a loop of n mispredicted
// its exit. `list` holds 4 readable entries.
[[gnu::target("sse4.1")]] inline void store_segments(const __m128* seg, int n, const uint32_t* list, Segment** cursor) {
  const __m128i live = _mm_cmpgt_epi32(_mm_set1_epi32(n), _mm_setr_epi32(0, 1, 2, 3));
  const __m128i at = _mm_loadu_si128(reinterpret_cast<const __m128i*>(list));
  alignas(16) uint32_t to[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(to), _mm_blendv_epi8(_mm_shuffle_epi32(at, 0), at, live));
  Segment* out[4];
  for (int k = 0; k < 4; ++k) out[k] = cursor[to[k]];
  for (int k = 0; k < 4; ++k) cursor[to[k]] = out[k] + 1;
  // Each list's next cache line is fetched for writing long before its next segment arrives (else the
  // read-for-ownership of every fresh line stalls the store).
  for (int k = 3; k >= 0; --k) {
    _mm_storeu_ps(reinterpret_cast<float*>(out[k]), seg[k]);
    _mm_prefetch(reinterpret_cast<const char*>(out[k] + 4), _MM_HINT_ET0);
  }
}

// A face slot as the count pass sees it: the face, and which of its edges bound it from below (kSlotPicks).
struct Slot {
  int face, lower;
};

// Count pass: each row's edge bounds, from the edge lines (cells within ±2^30 units of their box) or the
// __int128 walk, turned into the faces' spans in the memo; each row's covered pixels counted.
template <class L>
[[gnu::always_inline]] inline void count_rows(const std::array<SnappedPoint, 4>& q, const std::array<int, 6>& from,
                                             const std::array<int, 6>& to, const std::array<Slot, 4>& slots,
                                             const Rows& rows, bool small, const ListMap& lists, int clip_end,
                                             const CountEmit& emit) {
  const PixelSpan xs = rows.xs, ys = rows.ys;
  const int width = xs.last - xs.first + 1, height = ys.last - ys.first + 1;
  uint32_t* memo = emit.memo->reserve(static_cast<std::size_t>(height) * kRowWords);
  emit.memo->commit(static_cast<std::size_t>(height) * kRowWords);

  // pick[c]'s 16-bit lanes as two 64-bit halves.
  uint64_t lower_lanes[3] = {}, upper_lanes[3] = {};
  for (int k = 0; k < 4; ++k) {
    const SlotPicks& sp = k >= rows.npos && k < 4 - rows.nneg ? kEmptySlot : kSlotPicks[slots[k].face][slots[k].lower];
    for (int c = 0; c < 3; ++c) lower_lanes[c] |= sp.lower[c] << 16 * k, upper_lanes[c] |= sp.upper[c] << 16 * k;
  }
  const __m128i pick[3] = {_mm_set_epi64x(static_cast<int64_t>(upper_lanes[0]), static_cast<int64_t>(lower_lanes[0])),
                           _mm_set_epi64x(static_cast<int64_t>(upper_lanes[1]), static_cast<int64_t>(lower_lanes[1])),
                           _mm_set_epi64x(static_cast<int64_t>(upper_lanes[2]), static_cast<int64_t>(lower_lanes[2]))};
  const __m128i lane = _mm_setr_epi32(0, 1, 2, 3);
  const __m128i pos = _mm_cmpgt_epi32(_mm_set1_epi32(rows.npos), lane);
  const __m128i neg = _mm_cmpgt_epi32(lane, _mm_set1_epi32(3 - rows.nneg));

  auto count_run = [&](int first, int end, int j) __attribute__((always_inline)) {
    // Runs within one tile are runs of consecutive lists; those past the run up to the bin's edge are
    // this thread's too.
    for (int i = first; i < end;) {
      const int x = xs.first + i;
      const int tile_end = lists.tile_end(x);
      const int run = std::min(end - i, tile_end - x);
      L::count(emit.count + lists.list(x, j), run, std::min(tile_end, clip_end) - x);
      i += run;
    }
  };
  auto count_row = [&](__m128i bounds, int j) __attribute__((always_inline)) {
    const auto [first, end] = row_words(bounds, pick, pos, neg, width, memo);
    memo += kRowWords;
    count_run(first, end, j);
  };
  if (small) {
    EdgeLines lines;
    lines.set(q, from, to, height);
    int r = 0;
    if constexpr (L::row_pairs)
      for (; r + 1 < height; r += 2, memo += 2 * kRowWords) {
        const auto run = L::row_pair(lines, r, width, pick, pos, neg, memo);
        count_run(run[0], run[1], ys.first + r);
        count_run(run[2], run[3], ys.first + r + 1);
      }
    for (; r < height; ++r) count_row(L::bounds(lines, r, width), ys.first + r);
  } else {
    std::array<EdgeWalk, 6> walk;
    for (int e = 0; e < 6; ++e) walk[e].start(q[from[e]], q[to[e]]);
    for (int r = 0; r < height; ++r) {
      int16_t b[6];
      for (int e = 0; e < 6; ++e) b[e] = static_cast<int16_t>(walk[e].bound(width)), walk[e].next_row();
      count_row(_mm_setr_epi16(b[0], b[1], b[2], b[3], b[4], b[5], 0, static_cast<int16_t>(width)), ys.first + r);
    }
  }
}

// Fill pass from the memo. Per row, the fragments of the faces of one orientation go into the buffer B,
// those of the other into the front buffer, both at the row's packed place, W pixels per step (pre-stepped
// values, whole lanes: spans of an orientation go left to right, so the next overwrites a step's excess);
// then B and the front fragments are combined into segments W pixels per step, the last step masked to
// the effective count (the paper's nb_f).
template <class L>
[[gnu::always_inline]] inline void fill_rows(const FacePlanes& faces, const Rows& rows,
                                            const std::array<glm::dvec3, 4>& p, const std::array<double, 4>& s,
                                            const ListMap& lists, FillBuffer& buffer, const FillEmit& emit) {
  const PixelSpan xs = rows.xs, ys = rows.ys;
  const double zlo = std::min({p[0].z, p[1].z, p[2].z, p[3].z}), zhi = std::max({p[0].z, p[1].z, p[2].z, p[3].z});
  const float slo = static_cast<float>(std::min({s[0], s[1], s[2], s[3]}));
  const float shi = static_cast<float>(std::max({s[0], s[1], s[2], s[3]}));
  const int width = xs.last - xs.first + 1;
  const int capacity = std::max(kPackedPixels, width);
  // 2·W entries of slack: a step's excess past the last row, and combine's whole-lane loads past it.
  buffer.reserve(static_cast<std::size_t>(capacity) + 2 * L::width);
  const uint32_t* memo = emit.memo->data() + emit.memo_read;
  emit.memo_read += static_cast<std::size_t>(ys.last - ys.first + 1) * kRowWords;
  constexpr uint32_t kColumn = (1u << (kSpanFirstShift - kSpanEndShift)) - 1;
  int packed = 0;
  auto combine = [&]() __attribute__((always_inline)) {
    for (int k = 0; k < packed; k += L::width)
      L::combine(buffer.z.data() + k, buffer.s.data() + k, buffer.zf.data() + k, buffer.sf.data() + k, buffer.list.data() + k,
                 std::min(L::width, packed - k), zlo, zhi, slo, shi, emit.cursor);
    packed = 0;
  };

  // Pre-stepped interpolation: each face's depth and scalar at the row's first pixel centre, stepped by
  // their planes' y slopes from row to row.
  std::array<double, 4> z_row, s_row;
  std::copy_n(faces.z0, 4, z_row.begin()), std::copy_n(faces.s0, 4, s_row.begin());
  // A box within one tile column (most are): each row's lists from one base, list(x, j) = base + x.
  const bool one_tile = lists.tile_end(xs.first) > xs.last;
  const int64_t* row_base = lists.row_base.data() + static_cast<std::size_t>(ys.first) * lists.tiles_x + lists.tile_col[xs.first];
  for (int j = ys.first; j <= ys.last; ++j, memo += kRowWords) {
    // The row's covered columns: from the first live negative span to the end of the last (memo[3]).
    int first = width;
    for (int k = 4 - rows.nneg; k < 4; ++k)
      if (memo[k] != 0) first = std::min(first, static_cast<int>(memo[k] >> kSpanFirstShift));
    const int end = static_cast<int>(memo[3] >> kSpanEndShift & kColumn);
    if (first < end) {
      if (packed + end - first > capacity) combine();
      const int base = packed - first;
      for (int k = rows.npos - 1; k >= 0; --k) {
        const uint32_t w = memo[k], f = w & 3;
        const int span_end = static_cast<int>(w >> kSpanEndShift & kColumn);
        for (int i = static_cast<int>(w >> kSpanFirstShift); i < span_end; i += L::width)
          L::fill(z_row[f] + faces.zx[f] * i, faces.zx[f], s_row[f] + faces.sx[f] * i, faces.sx[f], buffer.z.data() + base + i,
                  buffer.s.data() + base + i);
      }
      for (int k = 4 - rows.nneg; k < 4; ++k) {
        const uint32_t w = memo[k], f = w & 3;
        const int span_end = static_cast<int>(w >> kSpanEndShift & kColumn);
        for (int i = static_cast<int>(w >> kSpanFirstShift); i < span_end; i += L::width)
          L::fill(z_row[f] + faces.zx[f] * i, faces.zx[f], s_row[f] + faces.sx[f] * i, faces.sx[f], buffer.zf.data() + base + i,
                  buffer.sf.data() + base + i);
      }
      // Within a tile, consecutive pixels' lists are consecutive (and lists number below 2^32: the image
      // is at most 32768² pixels).
      if (one_tile) {
        L::lists(buffer.list.data() + packed, static_cast<uint32_t>(*row_base + xs.first + first), end - first);
      } else {
        for (int i = first; i < end;) {
          const int x = xs.first + i;
          const int run = std::min(end - i, lists.tile_end(x) - x);
          L::lists(buffer.list.data() + base + i, static_cast<uint32_t>(lists.list(x, j)), run);
          i += run;
        }
      }
      packed += end - first;
    }
    for (int k = 0; k < 4; ++k) z_row[k] += faces.zy[k], s_row[k] += faces.sy[k];
    row_base += lists.tiles_x;
  }
  combine();
}

// A cell's record in the memo ahead of its rows: its box within the bin (12 bits a bound), how many faces
// of each orientation, and the face in each slot; or one 0 for a cell the count pass dropped, so that the
// fill neither finds its box nor classifies its faces again.
struct CellHeader {
  static constexpr int kWords = 2;
  static void write(Memo& memo, const Rows& rows, const Clip& clip, const std::array<Slot, 4>& slots) {
    uint32_t* m = memo.reserve(kWords);
    m[0] = static_cast<uint32_t>(rows.xs.first - clip.x0) | static_cast<uint32_t>(rows.xs.last - clip.x0) << 12 |
           static_cast<uint32_t>(rows.npos) << 24 | static_cast<uint32_t>(rows.nneg) << 27;
    m[1] = static_cast<uint32_t>(rows.ys.first - clip.y0) | static_cast<uint32_t>(rows.ys.last - clip.y0) << 12;
    for (int k = 0; k < 4; ++k) m[1] |= static_cast<uint32_t>(slots[k].face) << (24 + 2 * k);
    memo.commit(kWords);
  }
  static void drop(Memo& memo) {
    *memo.reserve(1) = 0;
    memo.commit(1);
  }
};
static_assert(kMaxBin <= 1 << 12);

// Count pass over one cell clipped to one bin: its box, faces classified by the sign of their snapped area
// (positive ones in slots [0, npos), negative ones in [4 − nneg, 4)), then its rows.
template <class L>
[[gnu::always_inline]] inline void count_cell(const Mesh& mesh, const ScreenVertices& screen, const Camera& camera,
                                             const ListMap& lists, std::size_t c, const Clip& clip, const CountEmit& emit) {
  const glm::uvec4 t = mesh.tets[c];
  std::array<SnappedPoint, 4> q;
  PixelSpan xs, ys;
  if (!cell_box(mesh, screen, camera, c, q, xs, ys)) return CellHeader::drop(*emit.memo);
  xs = {std::max(xs.first, clip.x0), std::min(xs.last, clip.x1)};
  ys = {std::max(ys.first, clip.y0), std::min(ys.last, clip.y1)};
  if (xs.last < xs.first || ys.last < ys.first) return CellHeader::drop(*emit.memo);
  // Local coordinates: origin at the corner of the first pixel centre's cell, so pixel i of the span is
  // local column i − xs.first. Edge functions and areas are unchanged by an integer translation, and
  // small enough here for 64-bit arithmetic in all but huge cells.
  const int64_t ox = int64_t{xs.first} * kSubpixel, oy = int64_t{ys.first} * kSubpixel;
  int64_t reach = 0;
  for (auto& v : q) {
    v = {v.x - ox, v.y - oy};
    reach = std::max({reach, std::abs(v.x), std::abs(v.y)});
  }
  const bool small = reach < (int64_t{1} << 30) - kSubpixel;

  std::array<Slot, 4> slots{};
  int npos = 0, nneg = 0;
  // Canonical direction of local edge e: from the vertex with the lower global id.
  std::array<int, 6> from, to;
  for (int e = 0; e < 6; ++e) {
    from[e] = kEdges[e][0], to[e] = kEdges[e][1];
    if (t[from[e]] > t[to[e]]) std::swap(from[e], to[e]);
  }
  for (int fi = 0; fi < 4; ++fi) {
    const auto& f = kFaces[fi];
    const SnappedPoint a = q[f[0]], b = q[f[1]], d = q[f[2]];
    const int sign = small ? ((b.x - a.x) * (d.y - a.y) - (b.y - a.y) * (d.x - a.x) > 0) -
                                 ((b.x - a.x) * (d.y - a.y) - (b.y - a.y) * (d.x - a.x) < 0)
                           : (orient2d(a, b, d) > 0) - (orient2d(a, b, d) < 0);
    if (sign == 0) continue;
    int lower = 0;
    for (int k = 0; k < 3; ++k) {
      const int e = kFaceEdges[fi][k];
      const int o = from[e] == f[k] ? sign : -sign;
      const int64_t dy = q[to[e]].y - q[from[e]].y;
      // G = −dy·2^24: the face's side of the edge grows with i where o·G > 0; a horizontal edge's test
      // holds on its + side.
      lower |= (dy != 0 ? (o > 0) == (dy < 0) : o > 0) << k;
    }
    slots[sign > 0 ? npos++ : 3 - nneg++] = {fi, lower};
  }
  if (npos == 0 || nneg == 0) return CellHeader::drop(*emit.memo);
  const Rows rows{xs, ys, npos, nneg};
  CellHeader::write(*emit.memo, rows, clip, slots);
  count_rows<L>(q, from, to, slots, rows, small, lists, clip.x1 + 1, emit);
}

// Fill pass over one cell clipped to one bin, from its record in the memo: the faces' depth and scalar
// planes, then its rows.
template <class L>
[[gnu::always_inline]] inline void fill_cell(const Mesh& mesh, const ScreenVertices& screen, const ListMap& lists,
                                            FillBuffer& buffer, std::size_t c, const Clip& clip, const FillEmit& emit) {
  const uint32_t* m = emit.memo->data() + emit.memo_read;
  if (m[0] == 0) {
    emit.memo_read += 1;
    return;
  }
  emit.memo_read += CellHeader::kWords;
  const Rows rows{{clip.x0 + static_cast<int>(m[0] & 0xfff), clip.x0 + static_cast<int>(m[0] >> 12 & 0xfff)},
                  {clip.y0 + static_cast<int>(m[1] & 0xfff), clip.y0 + static_cast<int>(m[1] >> 12 & 0xfff)},
                  static_cast<int>(m[0] >> 24 & 7), static_cast<int>(m[0] >> 27 & 7)};
  std::array<glm::dvec3, 4> p;
  std::array<double, 4> s;
  cell_values(mesh, screen, c, p, s);
  FacePlanes faces;
  L::face_planes(p, s, m[1] >> 24, rows.xs.first + 0.5, rows.ys.first + 0.5, faces);
  fill_rows<L>(faces, rows, p, s, lists, buffer, emit);
}

template <class L, class Emit>
[[gnu::always_inline]] inline void project_cell(const Mesh& mesh, const ScreenVertices& screen, const Camera& camera,
                                               const ListMap& lists, FillBuffer& buffer, std::size_t c, const Clip& clip,
                                               const Emit& emit) {
  if constexpr (Emit::counting) count_cell<L>(mesh, screen, camera, lists, c, clip, emit);
  else fill_cell<L>(mesh, screen, lists, buffer, c, clip, emit);
}

// The `sse` and `avx2` modules: project_cell with lane policy L.
template <class L>
struct SpanKernel {
  static constexpr int lanes = L::width;
  template <class Emit>
  static void project(const Mesh& mesh, const ScreenVertices& screen, const Camera& camera, const ListMap& lists,
                      FillBuffer& buffer, std::size_t c, const Clip& clip, const Emit& emit) {
    // Inlined into the policy's instruction set, and the lane functions into it.
    L::run([&]() __attribute__((always_inline)) { project_cell<L>(mesh, screen, camera, lists, buffer, c, clip, emit); });
  }
};
template <class L>
using SpanProjector = CellProjector<SpanKernel<L>>;

}  // namespace strata::span
