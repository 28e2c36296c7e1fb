#pragma once
// The paper's SIMD rasteriser (§4.2), shared by the `sse` and `avx2` projectors, each of which
// instantiates it with its lane policy; and CellProjector, the module around any cell kernel (these two,
// `halfspace` and `halfspace8`). The translation units are built for the baseline ISA: a cell's kernel is
// inlined into the policy's `run`, the one function compiled for its instruction set (gnu::target), so
// nothing the linker merges across units (inline functions and templates from this file, glm or the
// standard library) carries AVX2 instructions into code that runs on a CPU without them.
//
// Per cell: project the 4 vertices, reject the cell if its box misses the image, classify the faces by
// the sign of their snapped area, then scanline by scanline: rasterise the faces of one orientation into a
// row buffer of (depth, scalar) fragments and the faces of the other against it, W pixels per step, the
// last step masked to the effective count (the paper's nb_f), values pre-stepped from row to row. Span
// ends are exact: each edge's first covered pixel on a row is ceil of an exact rational, walked from row
// to row in integers (quotient and remainder), so coverage is bit for bit the scalar reference's top-left
// rule (coverage.hpp). The edges are walked once, in the count pass, which leaves each row's face spans in
// the bin's memo for the fill.
#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>
#include <utility>
#include <vector>

#include "camera.hpp"
#include "coverage.hpp"
#include "mesh.hpp"
#include "projection_driver.hpp"
#include "projector.hpp"
#include "tile_layout.hpp"

namespace strata::span {

using i128 = __int128;

// floor(a / b) for b > 0, far cheaper in doubles than an integer division, which the setup of every cell
// needs twelve of. For |a|, b < 2^51 the rounded quotient's floor is exact: a/b = m + r/b with 0 < r < b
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

// One canonical edge (lower global vertex id first) walked down the rows: F(i) = C + G·i is the edge
// function at pixel centre i of the current row, exact in T (int64 for cells within ±2^30 units of the
// origin, __int128 beyond). Non-horizontal edges keep bound = ceil(−C/G), the first centre on the side
// where F·sign(G) ≥ 0; horizontal ones keep C itself. Coordinates are relative to an origin on a pixel
// centre's corner, which leaves every edge function's value unchanged (exact integers).
template <class L, class T>
struct EdgeWalk {
  bool horizontal;
  int64_t dx;
  T C, K;    // horizontal: F on this row, and its step per row
  T g;       // |G|
  T Q, R;    // bound Q = ceil(n/g), n = Q·g − R with 0 ≤ R < g
  T KQ, KR;  // n's step per row, k' = KQ·g + KR with 0 ≤ KR < g

  void start(SnappedPoint a, SnappedPoint b) {
    dx = b.x - a.x;
    const int64_t dy = b.y - a.y;
    C = T(dx) * (kSubpixel / 2 - a.y) - T(dy) * (kSubpixel / 2 - a.x);
    K = T(dx) * kSubpixel;
    horizontal = dy == 0;
    if (horizontal) return;
    const T G = -T(dy) * kSubpixel;
    const int sign = G > 0 ? 1 : -1;
    g = G > 0 ? G : -G;
    const T n = sign > 0 ? -C : C;
    Q = -floor_div<T>(-n, g);
    R = Q * g - n;
    const T k = sign > 0 ? -K : K;
    KQ = floor_div<T>(k, g);
    KR = k - KQ * g;
  }
  void next_row() {
    if (horizontal) {
      C += K;
      return;
    }
    // Branch-free carry: rows alternate between carrying and not too irregularly to predict.
    Q += KQ;
    R -= KR;
    const T borrow = R < 0;
    R += g & -borrow;
    Q += borrow;
  }
};

// A face's use of one edge: as the lower bound of its spans (the face lies where F·sign(G) grows), as
// the upper bound, or, for a horizontal edge, as an all-or-nothing test of the row.
struct FaceEdge {
  int edge;
  int orientation;  // the face's orientation as seen along the canonical edge
  bool lower;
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

// Per-thread scratch: the row buffer B of the paper.
struct RowBuffer {
  std::vector<double> z;
  std::vector<float> s;
};

// Row r's list index of pixel i is row_base[r·tiles_x + tile column of i] + i (lists are stored tile by
// tile, row-major within a tile).
struct ListMap {
  std::vector<int64_t> row_base;
  std::vector<int> tile_col, tile_x_end;
  int tiles_x = 1;

  explicit ListMap(const TileLayout& layout) : tiles_x(layout.tiles_x()) {
    tile_col.resize(layout.width());
    for (int i = 0; i < layout.width(); ++i) tile_col[i] = layout.tile_of(i, 0) % layout.tiles_x();
    tile_x_end.resize(tiles_x);
    for (int tx = 0; tx < tiles_x; ++tx) tile_x_end[tx] = layout.tile(tx).x1;
    row_base.resize(static_cast<std::size_t>(layout.height()) * tiles_x);
    for (int j = 0; j < layout.height(); ++j)
      for (int tx = 0; tx < tiles_x; ++tx) {
        const int t = layout.tile_of(0, j) / tiles_x * tiles_x + tx;
        const TileRect r = layout.tile(t);
        row_base[static_cast<std::size_t>(j) * tiles_x + tx] =
            static_cast<int64_t>(layout.tile_begin(t)) + static_cast<int64_t>(j - r.y0) * r.width() - r.x0;
      }
  }
  // One past the last pixel column of the tile holding column i.
  int tile_end(int i) const { return tile_x_end[tile_col[i]]; }
  std::size_t list(int i, int j) const {
    return static_cast<std::size_t>(row_base[static_cast<std::size_t>(j) * tiles_x + tile_col[i]] + i);
  }
};

struct Rows {
  PixelSpan xs, ys;
  int npos, nneg;
};

// The count pass leaves, per row of a cell, each face's span in the bin's memo (the positive faces' first,
// left to right, then the negative faces'), so the fill walks no edge again: one word a span, its first
// local column in the high bits so that words order as their spans do, then one past its last, then the
// face's slot in project_cell's faces. An empty span is 0. Columns of a box clipped to its bin fit 13 bits.
constexpr int kSpanEndShift = 2, kSpanFirstShift = 15;
static_assert(kMaxBin < (1 << (kSpanFirstShift - kSpanEndShift)));
inline uint32_t span_word(PixelSpan sp, int slot) {
  return sp.last < sp.first ? 0u
                            : static_cast<uint32_t>(sp.first) << kSpanFirstShift |
                                  static_cast<uint32_t>(sp.last + 1) << kSpanEndShift | static_cast<uint32_t>(slot);
}

// Count pass: walk the edges down the rows, count each row's covered pixels, leave every face's span in
// the memo.
template <class L, class T, class Face>
[[gnu::always_inline]] inline void count_rows(const std::array<SnappedPoint, 4>& q, const std::array<int, 6>& from,
                                             const std::array<int, 6>& to, const std::array<Face, 4>& faces,
                                             const Rows& rows, const ListMap& lists, int clip_end,
                                             const CountEmit& emit) {
  const PixelSpan xs = rows.xs, ys = rows.ys;
  std::array<EdgeWalk<L, T>, 6> walk;
  for (int e = 0; e < 6; ++e) walk[e].start(q[from[e]], q[to[e]]);
  const int width = xs.last - xs.first + 1;
  const int per_row = rows.npos + rows.nneg;
  uint32_t* memo = emit.memo->reserve(static_cast<std::size_t>(ys.last - ys.first + 1) * per_row);
  emit.memo->commit(static_cast<std::size_t>(ys.last - ys.first + 1) * per_row);

  // A face's span on a row is [max of its lower bounds, min of its upper bounds − 1], read branch-free
  // from the row's bounds: bound[e] for edge e (clamped to the box, which changes no span), and for a
  // horizontal edge, whose test holds for a whole row or none of it, 0 where it holds and width where it
  // fails, for either orientation (bound[e] for +, bound[6 + e] for −); bound[12] = 0 and bound[13] =
  // width stand in for edges a face does not bound on that side.
  std::array<int, 14> bound{};
  bound[13] = width;
  std::array<std::array<uint8_t, 6>, 4> use{};  // per face slot: three lower, three upper bound indices
  for (int k = 0; k < 4; ++k) {
    use[k] = {12, 12, 12, 13, 13, 13};
    if (k >= rows.npos && k < 4 - rows.nneg) continue;  // no face in this slot
    int nl = 0, nh = 3;
    for (const FaceEdge& fe : faces[k].edges) {
      if (walk[fe.edge].horizontal) use[k][nl++] = static_cast<uint8_t>(fe.orientation > 0 ? fe.edge : 6 + fe.edge);
      else if (fe.lower) use[k][nl++] = static_cast<uint8_t>(fe.edge);
      else use[k][nh++] = static_cast<uint8_t>(fe.edge);
    }
  }
  auto span_of = [&](int k) {
    const auto& u = use[k];
    return PixelSpan{std::max({bound[u[0]], bound[u[1]], bound[u[2]]}),
                     std::min({bound[u[3]], bound[u[4]], bound[u[5]]}) - 1};
  };

  for (int j = ys.first; j <= ys.last; ++j) {
    for (int e = 0; e < 6; ++e) {
      const EdgeWalk<L, T>& w = walk[e];
      if (!w.horizontal) {
        bound[e] = static_cast<int>(std::clamp<T>(w.Q, 0, width));
      } else {
        bound[e] = w.C > 0 || (w.C == 0 && w.dx > 0) ? 0 : width;
        bound[6 + e] = -w.C > 0 || (w.C == 0 && w.dx < 0) ? 0 : width;
      }
    }
    // At most three positive faces: a compare-exchange network on their words orders them left to right.
    uint32_t a = span_word(span_of(0), 0), b = 0, c = 0;
    if (rows.npos > 1) b = span_word(span_of(1), 1);
    if (rows.npos > 2) c = span_word(span_of(2), 2);
    auto order = [](uint32_t& u, uint32_t& v) {
      const uint32_t lo = std::min(u, v);
      v = std::max(u, v), u = lo;
    };
    order(a, b);
    order(b, c);
    order(a, b);
    const uint32_t sorted[3] = {a, b, c};
    // Empty spans (0) sort first: the faces' words are the last npos.
    for (int k = 0; k < rows.npos; ++k) memo[k] = sorted[3 - rows.npos + k];
    // The negative faces' spans tile the row's covered pixels (each is covered by one face of each
    // orientation), so one run over their union counts them all.
    int first = width, last = -1;
    for (int k = 4 - rows.nneg; k < 4; ++k) {
      const PixelSpan sp = span_of(k);
      memo[rows.npos + k - (4 - rows.nneg)] = span_word(sp, k);
      const bool empty = sp.last < sp.first;
      first = std::min(first, empty ? width : sp.first);
      last = std::max(last, empty ? -1 : sp.last);
    }
    // Runs within one tile are runs of consecutive lists; those past the run up to the bin's edge are
    // this thread's too.
    for (int i = first; i <= last;) {
      const int x = xs.first + i;
      const int tile_end = lists.tile_end(x);
      const int run = std::min(last - i + 1, tile_end - x);
      L::count(emit.count + lists.list(x, j), run, std::min(tile_end, clip_end) - x);
      i += run;
    }
    memo += per_row;
    for (auto& w : walk) w.next_row();
  }
}

// Fill pass from the memo: per row, the positive faces' fragments into the row buffer, then the negative
// faces' against it, W pixels per step, the last step masked to the effective count (the paper's nb_f).
template <class L, class Face>
[[gnu::always_inline]] inline void fill_rows(const std::array<Face, 4>& faces, const Rows& rows,
                                            const std::array<glm::dvec3, 4>& p, const std::array<double, 4>& s,
                                            const ListMap& lists, RowBuffer& row, const FillEmit& emit) {
  const PixelSpan xs = rows.xs, ys = rows.ys;
  const double zlo = std::min({p[0].z, p[1].z, p[2].z, p[3].z}), zhi = std::max({p[0].z, p[1].z, p[2].z, p[3].z});
  const float slo = static_cast<float>(std::min({s[0], s[1], s[2], s[3]}));
  const float shi = static_cast<float>(std::max({s[0], s[1], s[2], s[3]}));
  const int width = xs.last - xs.first + 1;
  // L::width entries of slack: combine loads whole lanes past a span's end (lanes beyond n are computed and
  // dropped), where copying n values into a temporary first stalled every step on store forwarding.
  const std::size_t padded = static_cast<std::size_t>(width) + L::width;
  if (row.z.size() < padded) row.z.resize(padded), row.s.resize(padded);
  const int per_row = rows.npos + rows.nneg;
  const uint32_t* memo = emit.memo->data() + emit.memo_read;
  emit.memo_read += static_cast<std::size_t>(ys.last - ys.first + 1) * per_row;
  constexpr uint32_t kColumn = (1u << (kSpanFirstShift - kSpanEndShift)) - 1;

  // Pre-stepped interpolation: each face's depth and scalar at the row's first pixel centre, stepped by
  // their planes' y slopes from row to row.
  std::array<double, 4> z_row{}, s_row{}, z_dy{}, s_dy{};
  for (int k = 0; k < 4; ++k) {
    if (k >= rows.npos && k < 4 - rows.nneg) continue;  // no face in this slot
    z_row[k] = faces[k].z.at(xs.first + 0.5, ys.first + 0.5), z_dy[k] = faces[k].z.vy;
    s_row[k] = faces[k].s.at(xs.first + 0.5, ys.first + 0.5), s_dy[k] = faces[k].s.vy;
  }
  for (int j = ys.first; j <= ys.last; ++j, memo += per_row) {
    // Back buffer: each step stores whole lanes, its excess landing past the span's end, so the spans
    // (disjoint, adjacent) go left to right and the next one overwrites it; lanes past the last span are
    // never used.
    for (int k = 0; k < rows.npos; ++k) {
      const uint32_t w = memo[k];
      const Face& f = faces[w & 3];
      const int end = static_cast<int>(w >> kSpanEndShift & kColumn);
      for (int i = static_cast<int>(w >> kSpanFirstShift); i < end; i += L::width)
        L::fill(z_row[w & 3] + f.z.vx * i, f.z.vx, s_row[w & 3] + f.s.vx * i, f.s.vx, row.z.data() + i, row.s.data() + i);
    }
    for (int k = rows.npos; k < per_row; ++k) {
      const uint32_t w = memo[k];
      const Face& f = faces[w & 3];
      const int end = static_cast<int>(w >> kSpanEndShift & kColumn);
      for (int i = static_cast<int>(w >> kSpanFirstShift); i < end;) {
        // Within a tile, consecutive pixels' lists are consecutive: a step stops at a tile's edge.
        const int x0 = xs.first + i;
        const int n = std::min({L::width, end - i, lists.tile_end(x0) - x0});
        L::combine(z_row[w & 3] + f.z.vx * i, f.z.vx, s_row[w & 3] + f.s.vx * i, f.s.vx, n, row.z.data() + i,
                   row.s.data() + i, zlo, zhi, slo, shi, emit.cursor + lists.list(x0, j));
        i += n;
      }
    }
    for (int k = 0; k < 4; ++k) z_row[k] += z_dy[k], s_row[k] += s_dy[k];
  }
}

template <class L, class Emit>
[[gnu::always_inline]] inline void project_cell(const Mesh& mesh, const ScreenVertices& screen, const Camera& camera, const ListMap& lists,
                  RowBuffer& row, std::size_t c, const Clip& clip, const Emit& emit) {
  const glm::uvec4 t = mesh.tets[c];
  std::array<SnappedPoint, 4> q;
  PixelSpan xs, ys;
  if (!cell_box(mesh, screen, camera, c, q, xs, ys)) return;
  std::array<glm::dvec3, 4> p{};
  std::array<double, 4> s{};
  if constexpr (!Emit::counting) cell_values(mesh, screen, c, p, s);
  xs = {std::max(xs.first, clip.x0), std::min(xs.last, clip.x1)};
  ys = {std::max(ys.first, clip.y0), std::min(ys.last, clip.y1)};
  if (xs.last < xs.first || ys.last < ys.first) return;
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

  struct Face {
    std::array<FaceEdge, 3> edges;
    Plane z, s;
  };
  std::array<Face, 4> faces;
  int npos = 0, nneg = 0;  // positive faces fill faces[0, npos), negative ones faces[4 − nneg, 4)
  // Canonical direction of local edge e: from the vertex with the lower global id.
  std::array<int, 6> from, to;
  for (int e = 0; e < 6 && Emit::counting; ++e) {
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
    Face& face = sign > 0 ? faces[npos++] : faces[3 - nneg++];
    for (int k = 0; k < 3 && Emit::counting; ++k) {
      const int e = kFaceEdges[fi][k];
      const int o = from[e] == f[k] ? sign : -sign;
      const int64_t dy = q[to[e]].y - q[from[e]].y;
      // G = −dy·2^24: the face's side of the edge grows with i where o·G > 0.
      face.edges[k] = {e, o, dy != 0 && ((o > 0) == (dy < 0))};
    }
    if constexpr (!Emit::counting) std::tie(face.z, face.s) = planes(p[f[0]], p[f[1]], p[f[2]], s[f[0]], s[f[1]], s[f[2]]);
  }
  if (npos == 0 || nneg == 0) return;

  const Rows rows{xs, ys, npos, nneg};
  if constexpr (Emit::counting) {
    if (small) count_rows<L, int64_t>(q, from, to, faces, rows, lists, clip.x1 + 1, emit);
    else count_rows<L, i128>(q, from, to, faces, rows, lists, clip.x1 + 1, emit);
  } else {
    fill_rows<L>(faces, rows, p, s, lists, row, emit);
  }
}

// A projector module around a cell kernel: Kernel::project(mesh, screen, camera, lists, row, cell, clip,
// emit) rasterises one cell clipped to one bin; Kernel::lanes (pixels per step) goes into the run record.
template <class Kernel>
class CellProjector final : public Projector {
 public:
  explicit CellProjector(const ModuleParams& p) : settings_(p) {}

  SegmentLists project(const Mesh& mesh, const Camera& camera, const TileLayout& layout) override {
    const std::vector<uint32_t> order = cell_order(mesh, camera, settings_.order);
    const ScreenVertices screen = screen_positions(mesh, camera, settings_.threads);
    const ListMap lists(layout);
    return project_cells(mesh, screen, camera, order, layout, settings_.threads, settings_.bin, stats_, std::move(spare_), memo_,
                         [&](std::size_t c, const Clip& clip, const auto& emit) {
                           thread_local RowBuffer row;
                           Kernel::project(mesh, screen, camera, lists, row, c, clip, emit);
                         });
  }

  nlohmann::json report() const override {
    nlohmann::json j = stats_.to_json();
    j["order"] = to_string(settings_.order);
    j["lanes"] = Kernel::lanes;
    return j;
  }

 private:
  ProjectorSettings settings_;
  ProjectionStats stats_;
  std::vector<Memo> memo_;
};

// The `sse` and `avx2` modules: project_cell with lane policy L.
template <class L>
struct SpanKernel {
  static constexpr int lanes = L::width;
  template <class Emit>
  static void project(const Mesh& mesh, const ScreenVertices& screen, const Camera& camera, const ListMap& lists,
                      RowBuffer& row, std::size_t c, const Clip& clip, const Emit& emit) {
    // Inlined into the policy's instruction set, and the lane functions into it.
    L::run([&]() __attribute__((always_inline)) { project_cell<L>(mesh, screen, camera, lists, row, c, clip, emit); });
  }
};
template <class L>
using SpanProjector = CellProjector<SpanKernel<L>>;

}  // namespace strata::span
