#pragma once
// What every projector shares: cells visited in a chosen order, binned by screen region, lists built
// count-then-fill. The image is cut into square bins of `bin` pixels; each bin holds, in visiting order,
// the cells whose pixel box meets it, and a kernel projects a cell clipped to one bin. Every pixel belongs
// to one bin, so its list is written by one thread, in visiting order, whatever the thread count; and a
// bin's lists stay in cache while its cells are rasterised, instead of every segment store missing.
#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cstdint>
#include <type_traits>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "core/camera.hpp"
#include "core/memory.hpp"
#include "core/mesh/mesh.hpp"
#include "core/module_params.hpp"
#include "core/parallel_for.hpp"
#include "core/segment_lists.hpp"
#include "projectors/cell_order.hpp"
#include "projectors/coverage.hpp"

namespace strata {

// Figures a projection reports (DESIGN.md run-record stats and the projector's own).
struct ProjectionStats {
  std::size_t segments = 0, covered_pixels = 0, longest_list = 0;
  std::vector<std::size_t> histogram;  // lists of length 0, 1, 2–3, 4–7, ..., [2^(k−1), 2^k)
  std::size_t peak_bytes = 0;          // the projection's own buffers at their largest
  std::size_t bin_entries = 0;         // cells times bins they meet
  int threads = 1, bin = 0;
  double bin_seconds = 0, count_seconds = 0, fill_seconds = 0;

  nlohmann::json to_json() const;
};

// The pixel rectangle a kernel may write, inclusive.
struct Clip {
  int x0, x1, y0, y1;
};

// A bin's memo: what a kernel's count pass may record of the bin's cells (in visiting order, which the
// fill pass repeats) so that its fill pass need not work it out again. Kernels that keep none leave it empty.
class Memo {
 public:
  // Room for n more words at the end (earlier pointers may move); commit says how many were written.
  uint32_t* reserve(std::size_t n) {
    if (size_ + n > words_.size()) words_.resize(std::max(words_.size() + words_.size() / 4, size_ + n));
    return words_.data() + size_;
  }
  void commit(std::size_t n) { size_ += n; }
  void clear() { size_ = 0; }
  const uint32_t* data() const { return words_.data(); }
  std::size_t bytes() const { return words_.size() * sizeof(uint32_t); }

 private:
  std::vector<uint32_t, BufferAllocator<uint32_t>> words_;
  std::size_t size_ = 0;
};
// The two ways a cell's segments are emitted: counted (first pass) or written (second). A kernel may test
// `counting` to skip computing values that the first pass throws away. Both carry the bin's memo;
// `memo_read` is where the fill pass has got to in it.
struct CountEmit {
  static constexpr bool counting = true;
  uint32_t* count;
  Memo* memo = nullptr;
  void operator()(std::size_t list, const Segment&) const { ++count[list]; }
  void add(std::size_t list) const { ++count[list]; }
};
struct FillEmit {
  static constexpr bool counting = false;
  Segment** cursor;  // per list: where its next segment goes
  const Memo* memo = nullptr;
  mutable std::size_t memo_read = 0;
  Segment* slot(std::size_t list) const { return cursor[list]++; }
  void operator()(std::size_t list, const Segment& s) const { *slot(list) = s; }
};

// The largest `bin` (pixels); kernels may rely on it to address a pixel of a clipped box in 12 bits.
constexpr int kMaxBin = 4096;

// The parameters every projector takes, and their values.
inline std::vector<ParamSpec> projector_params() {
  return {{"order", std::string("incoming"), "cell visiting order: as stored, or back to front by centroid depth",
           {"incoming", "centroid"}},
          {"threads", int64_t{0}, "worker threads; 0 = all cores (the output does not depend on it)", {}, 0.0, 1024.0},
          {"bin", int64_t{64}, "screen bins (pixels square) that keep a bin's lists in cache while it is rasterised", {},
           4.0, double(kMaxBin)}};
}
struct ProjectorSettings {
  explicit ProjectorSettings(const ModuleParams& p)
      : order(parse_cell_order(p.text("order"))), threads(static_cast<int>(p.integer("threads"))),
        bin(static_cast<int>(p.integer("bin"))) {}
  CellOrder order;
  int threads, bin;
};

// A tetrahedron's local topology: face f is the one opposite vertex f, its vertices in an order that
// turns the same way for every face; edge e joins kEdges[e]; kFaceEdges[f][k] is the edge joining
// kFaces[f][k] and kFaces[f][k + 1].
inline constexpr std::array<std::array<int, 3>, 4> kFaces{{{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}}};
inline constexpr int kEdges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
inline constexpr int kFaceEdges[4][3] = {{3, 5, 4}, {2, 5, 1}, {0, 4, 2}, {1, 3, 0}};

// Every vertex on screen, computed once per frame rather than once per visit of each cell holding it:
// x, y in pixels and depth, and x, y snapped (coverage.hpp). A vertex beyond ±kMaxScreenCoordinate pixels
// has no exact snap and is marked far (x = kFarVertex).
constexpr int64_t kFarVertex = INT64_MIN;
struct ScreenVertices {
  std::vector<glm::dvec3, BufferAllocator<glm::dvec3>> position;
  std::vector<SnappedPoint, BufferAllocator<SnappedPoint>> snapped;
  const glm::dvec3& operator[](std::size_t v) const { return position[v]; }
  std::size_t bytes() const { return position.capacity() * sizeof(glm::dvec3) + snapped.capacity() * sizeof(SnappedPoint); }
};
// Fills `out` on `threads` threads, reusing its memory.
void screen_positions(const Mesh& mesh, const Camera& camera, int threads, ScreenVertices& out);

// What a projector keeps from frame to frame so that the next frame neither faults nor zeroes it again on
// one thread (a frame that frees and re-allocates them spends up to a twentieth of its time in the kernel,
// zeroing the pages again): the vertices on screen, each cell's bin rectangle, the bins' cells and memos,
// the per-list counts and the fill's per-list cursors.
struct ProjectionBuffers {
  ScreenVertices screen;
  std::vector<uint64_t, BufferAllocator<uint64_t>> rect;
  std::vector<uint32_t, BufferAllocator<uint32_t>> bin_cells;
  std::vector<Memo> memo;
  std::vector<uint32_t, BufferAllocator<uint32_t>> counts;
  std::vector<Segment*, BufferAllocator<Segment*>> cursor;
};

// A cell's snapped vertices and the pixel centres its box covers within the image; false when it covers
// none. Only the snapped positions are read (one cache line per vertex, where counting needs no more),
// unless a vertex is far: then the unsnapped box tells a cell that misses the image from one too large
// for exact arithmetic, which check_screen_range reports.
inline bool cell_box(const Mesh& mesh, const ScreenVertices& screen, const Camera& camera, std::size_t c,
                     std::array<SnappedPoint, 4>& q, PixelSpan& xs, PixelSpan& ys) {
  const glm::uvec4 t = mesh.tets[c];
  bool far = false;
  for (int k = 0; k < 4; ++k) {
    q[k] = screen.snapped[t[k]];
    far |= q[k].x == kFarVertex;
  }
  if (far) {
    double xmin = screen[t.x].x, xmax = xmin, ymin = screen[t.x].y, ymax = ymin;
    for (int k = 1; k < 4; ++k) {
      const glm::dvec3& p = screen[t[k]];
      xmin = std::min(xmin, p.x), xmax = std::max(xmax, p.x), ymin = std::min(ymin, p.y), ymax = std::max(ymax, p.y);
    }
    if (!(xmax >= 0.0 && ymax >= 0.0 && xmin <= camera.width && ymin <= camera.height)) return false;
    check_screen_range(c, xmin, xmax, ymin, ymax);
  }
  int64_t qx0 = q[0].x, qx1 = qx0, qy0 = q[0].y, qy1 = qy0;
  for (int k = 1; k < 4; ++k) {
    qx0 = std::min(qx0, q[k].x), qx1 = std::max(qx1, q[k].x), qy0 = std::min(qy0, q[k].y), qy1 = std::max(qy1, q[k].y);
  }
  xs = centres_within(qx0, qx1, camera.width);
  ys = centres_within(qy0, qy1, camera.height);
  return xs.first <= xs.last && ys.first <= ys.last;
}

// What emitting a cell's segments needs besides its box: its vertices on screen (depths included) and its
// scalar at each of them.
inline void cell_values(const Mesh& mesh, const ScreenVertices& screen, std::size_t c, std::array<glm::dvec3, 4>& p,
                        std::array<double, 4>& s) {
  const glm::uvec4 t = mesh.tets[c];
  const bool point_data = mesh.scalar_location == ScalarLocation::point;
  for (int k = 0; k < 4; ++k) {
    p[k] = screen[t[k]];
    s[k] = point_data ? mesh.scalars[t[k]] : mesh.scalars[c];
  }
}

// Runs `project_cell(cell, clip, emit)` for every cell and each bin it meets, where emit(list, segment)
// appends to a list. The kernel is called once per pass (count, fill) and must emit the same both times.
// `kept`: the buffers kept from frame to frame.
template <class Kernel>
SegmentLists project_cells(const Mesh& mesh, const ScreenVertices& screen, const Camera& camera,
                           const std::vector<uint32_t>& order, const TileLayout& layout, int threads, int bin,
                           ProjectionStats& stats, SegmentLists&& spare, ProjectionBuffers& kept, Kernel&& project_cell) {
  const std::size_t cells = mesh.tets.size(), pixels = layout.pixel_count();
  const int t_count = threads > 0 ? threads : hardware_threads();
  const int bx = (camera.width + bin - 1) / bin, by = (camera.height + bin - 1) / bin;
  const std::size_t bins = static_cast<std::size_t>(bx) * by;
  auto cell_at = [&](std::size_t n) { return order.empty() ? n : order[n]; };
  // The buffers of one entry a pixel first, before any work, so that a frame too large for memory fails
  // at once, naming what it could not have (the segments, sized by the count pass, come later).
  const std::string frame = frame_name(camera.width, camera.height);
  size_buffer(kept.counts, pixels, "the per-pixel list counts of " + frame);
  size_buffer(kept.cursor, pixels, "the per-pixel fill cursors of " + frame);
  size_buffer(spare.offsets, pixels + 1, "the per-pixel list offsets of " + frame);

  // Binning, count then fill: thread t counts its run of cells per bin; each bin then lists thread 0's
  // cells, then thread 1's, ..., which is the visiting order.
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  const std::size_t runs = static_cast<std::size_t>(t_count);
  auto run_of = [&](std::size_t r) { return std::pair<std::size_t, std::size_t>{cells * r / runs, cells * (r + 1) / runs}; };
  std::vector<std::vector<uint32_t>> per_run(runs, std::vector<uint32_t>(bins + 1, 0));
  // Each cell's bin rectangle, found once for both binning passes (bin columns and rows fit 16 bits: an
  // image side is at most 32768 pixels); a cell that misses the image gets an empty one.
  std::vector<uint64_t, BufferAllocator<uint64_t>>& rect = kept.rect;
  size_buffer(rect, cells, "the bin rectangles of " + std::to_string(cells) + " cells");
  auto for_bins = [&](std::size_t c, auto&& f) {
    const uint64_t r = rect[c];
    const int i0 = static_cast<int>(r & 0xffff), i1 = static_cast<int>(r >> 16 & 0xffff);
    const int j0 = static_cast<int>(r >> 32 & 0xffff), j1 = static_cast<int>(r >> 48);
    for (int j = j0; j < j1; ++j)
      for (int i = i0; i < i1; ++i) f(static_cast<std::size_t>(j) * bx + i);
  };
  // Out of storage order (centroid), each cell's reads miss: fetch them ahead, as the bins' passes do.
  const bool ordered = !order.empty();
  parallel_for(runs, t_count, 1, [&](std::size_t b, std::size_t e) {
    for (std::size_t r = b; r < e; ++r) {
      auto [c0, c1] = run_of(r);
      for (std::size_t n = c0; n < c1; ++n) {
        if (ordered && n + 16 < c1) {
          __builtin_prefetch(&mesh.tets[order[n + 16]]);
          const glm::uvec4 t = mesh.tets[order[n + 8]];
          for (int v = 0; v < 4; ++v) __builtin_prefetch(&screen.snapped[t[v]]);
        }
        const std::size_t c = cell_at(n);
        PixelSpan xs, ys;
        std::array<SnappedPoint, 4> q;
        rect[n] = 0;
        if (cell_box(mesh, screen, camera, c, q, xs, ys))
          rect[n] = static_cast<uint64_t>(xs.first / bin) | static_cast<uint64_t>(xs.last / bin + 1) << 16 |
                    static_cast<uint64_t>(ys.first / bin) << 32 | static_cast<uint64_t>(ys.last / bin + 1) << 48;
        for_bins(n, [&](std::size_t k) { ++per_run[r][k]; });
      }
    }
  });
  std::vector<std::size_t> bin_begin(bins + 1, 0);
  {
    std::size_t sum = 0;
    for (std::size_t k = 0; k < bins; ++k) {
      bin_begin[k] = sum;
      for (std::size_t r = 0; r < runs; ++r) {
        const uint32_t c = per_run[r][k];
        per_run[r][k] = static_cast<uint32_t>(sum - bin_begin[k]);
        sum += c;
      }
    }
    bin_begin[bins] = sum;
  }
  std::vector<uint32_t, BufferAllocator<uint32_t>>& bin_cells = kept.bin_cells;
  size_buffer(bin_cells, bin_begin[bins],
              "the screen bins' cell lists of " + frame + " (" + std::to_string(bin_begin[bins]) + " entries)");
  parallel_for(runs, t_count, 1, [&](std::size_t b, std::size_t e) {
    for (std::size_t r = b; r < e; ++r) {
      auto [c0, c1] = run_of(r);
      for (std::size_t n = c0; n < c1; ++n) {
        const std::size_t c = cell_at(n);
        for_bins(n, [&](std::size_t k) { bin_cells[bin_begin[k] + per_run[r][k]++] = static_cast<uint32_t>(c); });
      }
    }
  });
  per_run.clear();
  per_run.shrink_to_fit();

  std::vector<Memo>& memo = kept.memo;
  memo.resize(bins);
  for (Memo& m : memo) m.clear();
  // Per-pixel passes over the image run on every thread too: on a small scene the frame is short enough
  // for serial ones to cost the second thread a tenth of its speed-up.
  constexpr std::size_t kPixelGrain = std::size_t{1} << 16;
  auto over_bins = [&](const auto& each) {
    parallel_for(bins, t_count, 1, [&](std::size_t b, std::size_t e) {
      for (std::size_t k = b; k < e; ++k) {
        auto emit = each;
        emit.memo = &memo[k];
        const int i = static_cast<int>(k % bx), j = static_cast<int>(k / bx);
        const Clip clip{i * bin, std::min(camera.width, (i + 1) * bin) - 1, j * bin, std::min(camera.height, (j + 1) * bin) - 1};
        const std::size_t end = bin_begin[k + 1];
        for (std::size_t n = bin_begin[k]; n < end; ++n) {
          // A bin's cells lie all over the mesh arrays: fetch a few cells ahead, or every vertex read misses.
          if (n + 16 < end) __builtin_prefetch(&mesh.tets[bin_cells[n + 16]]);
          if (n + 8 < end) {
            const glm::uvec4 t = mesh.tets[bin_cells[n + 8]];
            for (int v = 0; v < 4; ++v) {
              __builtin_prefetch(&screen.snapped[t[v]]);
              // Counting needs the cell's box and edges only: the snapped positions.
              if constexpr (!decltype(emit)::counting) {
                __builtin_prefetch(&screen[t[v]]);
                __builtin_prefetch(&mesh.scalars[mesh.scalar_location == ScalarLocation::point ? t[v] : bin_cells[n + 8]]);
              }
            }
          }
          project_cell(bin_cells[n], clip, emit);
        }
      }
    });
  };
  const auto t_binned = Clock::now();
  std::vector<uint32_t, BufferAllocator<uint32_t>>& counts = kept.counts;
  parallel_for(pixels, t_count, kPixelGrain, [&](std::size_t b, std::size_t e) {
    std::fill(counts.begin() + static_cast<std::ptrdiff_t>(b), counts.begin() + static_cast<std::ptrdiff_t>(e), 0u);
  });
  over_bins(CountEmit{counts.data()});
  const auto t_counted = Clock::now();
  SegmentLists lists;
  lists.allocate(layout, counts, std::move(spare), t_count);
  std::vector<Segment*, BufferAllocator<Segment*>>& cursor = kept.cursor;
  parallel_for(pixels, t_count, kPixelGrain, [&](std::size_t b, std::size_t e) {
    for (std::size_t p = b; p < e; ++p) cursor[p] = lists.segments.data() + lists.offsets[p];
  });
  over_bins(FillEmit{cursor.data()});
  const auto t_filled = Clock::now();
  std::size_t memo_bytes = 0;
  for (const Memo& m : memo) memo_bytes += m.bytes();

  stats = {};
  stats.bin_seconds = std::chrono::duration<double>(t_binned - t_start).count();
  stats.count_seconds = std::chrono::duration<double>(t_counted - t_binned).count();
  stats.fill_seconds = std::chrono::duration<double>(t_filled - t_counted).count();
  stats.threads = t_count;
  stats.bin = bin;
  stats.bin_entries = bin_cells.size();
  stats.segments = lists.segments.size();
  {
    struct Part {
      std::size_t covered = 0, longest = 0;
      std::array<std::size_t, 65> histogram{};
    };
    std::vector<Part> parts((pixels + kPixelGrain - 1) / kPixelGrain);
    parallel_for(pixels, t_count, kPixelGrain, [&](std::size_t b, std::size_t e) {
      Part& part = parts[b / kPixelGrain];
      for (std::size_t p = b; p < e; ++p) {
        const uint64_t n = lists.offsets[p + 1] - lists.offsets[p];
        part.covered += n > 0;
        part.longest = std::max<std::size_t>(part.longest, n);
        ++part.histogram[n == 0 ? 0 : static_cast<std::size_t>(std::bit_width(n))];
      }
    });
    std::array<std::size_t, 65> histogram{};
    for (const Part& part : parts) {
      stats.covered_pixels += part.covered;
      stats.longest_list = std::max(stats.longest_list, part.longest);
      for (std::size_t k = 0; k < histogram.size(); ++k) histogram[k] += part.histogram[k];
    }
    std::size_t used = histogram.size();
    while (used > 1 && histogram[used - 1] == 0) --used;
    stats.histogram.assign(histogram.begin(), histogram.begin() + static_cast<std::ptrdiff_t>(used));
  }
  // Every buffer of the projection lives through the whole frame, the kept ones and the lists' (reused from
  // frame to frame) at their capacity, which an earlier, larger frame may have left above this one's need;
  // the centroid sort's scratch is gone before the binning starts, but the kept buffers are there with it.
  stats.peak_bytes = screen.bytes() + order.size() * (sizeof(uint32_t) + kCellOrderScratchBytes) + rect.capacity() * sizeof(uint64_t) +
                     bin_cells.capacity() * sizeof(uint32_t) + bin_begin.size() * sizeof(std::size_t) + memo_bytes +
                     counts.capacity() * sizeof(uint32_t) + cursor.capacity() * sizeof(Segment*) +
                     lists.offsets.capacity() * sizeof(uint64_t) + lists.segments.capacity() * sizeof(Segment);
  return lists;
}

}  // namespace strata
