#pragma once
// The paper's SIMD rasteriser (§4.2), shared by the `sse` and `avx2` projectors, each of which
// instantiates it with its lane policy; and CellProjector, the module around any cell kernel (these two,
// `halfspace` and `halfspace8`). Only the policy's functions are compiled for the instruction set
// (gnu::target): the translation units themselves are built for the baseline, so no inline function or
// template the linker merges across units (from this file, glm or the standard library) can carry AVX2
// instructions into code that runs on a CPU without them.
//
// Per cell: project the 4 vertices, reject the cell if its box misses the image, classify the faces by
// the sign of their snapped area, then scanline by scanline: rasterise the faces of one orientation into a
// row buffer of (depth, scalar) fragments and the faces of the other against it, W pixels per step, the
// last step masked to the effective count (the paper's nb_f). Span ends are exact: each edge's first
// covered pixel on a row is ceil of an exact rational, walked from row to row in integers (quotient and
// remainder), so coverage is bit for bit the scalar reference's top-left rule (coverage.hpp).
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

// floor(a / b) for b > 0. For 64-bit operands below 2^52 a truncated double quotient is within two of
// the truth and a multiply fixes it: far cheaper than an integer division, which the setup of every cell
// needs twelve of.
template <class T>
T floor_div(T a, T b) {
  if constexpr (sizeof(T) == 8) {
    constexpr int64_t kExact = int64_t{1} << 52;
    if (a > -kExact && a < kExact && b < kExact) {
      // Truncation, not std::floor, which is a library call at this file's baseline ISA.
      T q = static_cast<T>(static_cast<double>(a) / static_cast<double>(b));
      T r = a - q * b;
      while (r < 0) --q, r += b;
      while (r >= b) ++q, r -= b;
      return q;
    }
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
  int bound() const { return static_cast<int>(std::clamp<T>(Q, INT32_MIN / 2, INT32_MAX / 2)); }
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

template <class L, class T, class Face, class Emit>
void rasterise(const std::array<SnappedPoint, 4>& q, const std::array<int, 6>& from, const std::array<int, 6>& to,
               const std::array<Face, 4>& faces, const Rows& rows, const std::array<glm::dvec3, 4>& p,
               const std::array<double, 4>& s, const ListMap& lists, RowBuffer& row, const Emit& emit) {
  const PixelSpan xs = rows.xs, ys = rows.ys;
  std::array<EdgeWalk<L, T>, 6> walk;
  for (int e = 0; e < 6; ++e) walk[e].start(q[from[e]], q[to[e]]);
  const double zlo = std::min({p[0].z, p[1].z, p[2].z, p[3].z}), zhi = std::max({p[0].z, p[1].z, p[2].z, p[3].z});
  const float slo = static_cast<float>(std::min({s[0], s[1], s[2], s[3]}));
  const float shi = static_cast<float>(std::max({s[0], s[1], s[2], s[3]}));
  const int width = xs.last - xs.first + 1;
  // L::width entries of slack: combine loads whole lanes past a span's end (lanes beyond n are computed and
  // dropped), where copying n values into a temporary first stalled every step on store forwarding.
  const std::size_t padded = static_cast<std::size_t>(width) + L::width;
  if (row.z.size() < padded) row.z.resize(padded), row.s.resize(padded);

  // A face's span on the current row, in local columns.
  auto span_of = [&](const Face& f) {
    int lo = 0, hi = width - 1;
    for (const FaceEdge& fe : f.edges) {
      const EdgeWalk<L, T>& w = walk[fe.edge];
      if (w.horizontal) {
        const T v = fe.orientation > 0 ? w.C : -w.C;
        if (!(v > 0 || (v == 0 && w.dx * fe.orientation > 0))) return PixelSpan{1, 0};
      } else if (fe.lower) {
        lo = std::max(lo, w.bound());
      } else {
        hi = std::min(hi, w.bound() - 1);
      }
    }
    return PixelSpan{lo, hi};
  };

  for (int j = ys.first; j <= ys.last; ++j) {
    const double y = j + 0.5;
    if constexpr (!Emit::counting) {
      // Back buffer: the positive faces' fragments along the row. Each step stores whole lanes, its
      // excess landing past the span's end, so the faces' spans (disjoint, adjacent) go left to right and
      // the next span overwrites it; lanes past the last span are never used.
      auto fill = [&](const Face& f, PixelSpan sp) {
        for (int i = sp.first; i <= sp.last; i += L::width) {
          const double x = xs.first + i + 0.5;
          L::fill(f.z.at(x, y), f.z.vx, f.s.at(x, y), f.s.vx, row.z.data() + i, row.s.data() + i);
        }
      };
      // At most three faces: a compare-exchange network in registers (std::sort's spills stalled on
      // store forwarding).
      PixelSpan a = span_of(faces[0]), b{1, 0}, c{1, 0};
      const Face *fa = &faces[0], *fb = fa, *fc = fa;
      if (rows.npos > 1) b = span_of(faces[1]), fb = &faces[1];
      if (rows.npos > 2) c = span_of(faces[2]), fc = &faces[2];
      auto order = [](PixelSpan& u, const Face*& fu, PixelSpan& v, const Face*& fv) {
        if (v.first < u.first) std::swap(u, v), std::swap(fu, fv);
      };
      order(a, fa, b, fb);
      order(b, fb, c, fc);
      order(a, fa, b, fb);
      fill(*fa, a);
      fill(*fb, b);
      fill(*fc, c);
    }
    for (int k = 4 - rows.nneg; k < 4; ++k) {
      const PixelSpan sp = span_of(faces[k]);
      if constexpr (Emit::counting) {
        // Runs of the span within one tile are runs of consecutive lists.
        for (int i = sp.first; i <= sp.last;) {
          const int x = xs.first + i;
          const int run = std::min(sp.last - i + 1, lists.tile_end(x) - x);
          uint32_t* c = emit.count + lists.list(x, j);
          for (int m = 0; m < run; ++m) ++c[m];
          i += run;
        }
      } else {
        for (int i = sp.first; i <= sp.last; i += L::width) {
          const int n = std::min(L::width, sp.last - i + 1);
          // Within a tile, consecutive pixels' lists are consecutive.
          Segment* out[L::width];
          const int x0 = xs.first + i;
          Segment** cursor = emit.cursor + lists.list(x0, j);
          if (lists.tile_end(x0) >= x0 + n)
            for (int m = 0; m < n; ++m) out[m] = cursor[m]++;
          else
            for (int m = 0; m < n; ++m) out[m] = emit.slot(lists.list(x0 + m, j));
          static_assert(L::width <= 8);
          const double x = xs.first + i + 0.5;
          L::combine(faces[k].z.at(x, y), faces[k].z.vx, faces[k].s.at(x, y), faces[k].s.vx, n, row.z.data() + i,
                     row.s.data() + i, zlo, zhi, slo, shi, out);
        }
      }
    }
    for (auto& w : walk) w.next_row();
  }
}

template <class L, class Emit>
void project_cell(const Mesh& mesh, const ScreenVertices& screen, const Camera& camera, const ListMap& lists,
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
    Face face;
    for (int k = 0; k < 3; ++k) {
      const int e = kFaceEdges[fi][k];
      const int o = from[e] == f[k] ? sign : -sign;
      const int64_t dy = q[to[e]].y - q[from[e]].y;
      // G = −dy·2^24: the face's side of the edge grows with i where o·G > 0.
      face.edges[k] = {e, o, dy != 0 && ((o > 0) == (dy < 0))};
    }
    if constexpr (!Emit::counting) std::tie(face.z, face.s) = planes(p[f[0]], p[f[1]], p[f[2]], s[f[0]], s[f[1]], s[f[2]]);
    if (sign > 0) faces[npos++] = face;
    else faces[3 - nneg++] = face;
  }
  if (npos == 0 || nneg == 0) return;

  const Rows rows{xs, ys, npos, nneg};
  if (small) rasterise<L, int64_t>(q, from, to, faces, rows, p, s, lists, row, emit);
  else rasterise<L, i128>(q, from, to, faces, rows, p, s, lists, row, emit);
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
    project_cell<L>(mesh, screen, camera, lists, row, c, clip, emit);
  }
};
template <class L>
using SpanProjector = CellProjector<SpanKernel<L>>;

}  // namespace strata::span
