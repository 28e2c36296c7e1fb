#include "core/batch.hpp"

#include <string>

#include "core/error.hpp"

namespace strata {

namespace {

// `first_segment(r)`: row r's first segment, the frame's total at r = rows().size().
template <class FirstSegment>
std::vector<Batch> plan_rows(const TileLayout& layout, SegmentLists* lists, std::size_t list_count, FirstSegment first_segment,
                             uint64_t max_segments) {
  const auto& rows = layout.rows();
  std::vector<Batch> out;
  std::size_t first = 0;  // first row of the batch being gathered
  auto segments_of = [&](std::size_t r0, std::size_t r1) { return first_segment(r1) - first_segment(r0); };
  auto flush = [&](std::size_t end) {
    if (end == first) return;
    Batch b;
    b.lists = lists;
    b.rows = std::span<const TileRow>(rows.data() + first, end - first);
    b.list_begin = rows[first].list_begin;
    b.list_end = end < rows.size() ? rows[end].list_begin : list_count;
    b.segment_begin = first_segment(first);
    b.segment_end = first_segment(end);
    out.push_back(b);
    first = end;
  };
  for (int k = 0; k < layout.tile_count(); ++k) {
    const int t = layout.tile_in_order(k);
    const std::size_t r0 = layout.tile_first_row(t), r1 = r0 + static_cast<std::size_t>(layout.tile(t).height());
    if (segments_of(first, r1) <= max_segments) continue;
    flush(r0);
    if (segments_of(r0, r1) <= max_segments) continue;
    // The tile alone is too big: its rows, gathered as many as fit.
    for (std::size_t r = r0; r < r1; ++r) {
      if (segments_of(r, r + 1) > max_segments) {
        const auto [x, y] = layout.pixel_of(rows[r].list_begin);
        throw Error("tile " + std::to_string(t) + " row y=" + std::to_string(y) + " holds " +
                    std::to_string(segments_of(r, r + 1)) + " segments, more than one batch can hold (" +
                    std::to_string(max_segments) + "); use more tiles (render.tiles)");
      }
      if (segments_of(first, r + 1) > max_segments) flush(r);
    }
  }
  flush(rows.size());
  return out;
}

}  // namespace

std::vector<Batch> plan_batches(SegmentLists& lists, uint64_t max_segments) {
  const auto& rows = lists.layout.rows();
  return plan_rows(lists.layout, &lists, lists.list_count(),
                   [&](std::size_t r) { return lists.offsets[r < rows.size() ? rows[r].list_begin : lists.list_count()]; }, max_segments);
}

std::vector<Batch> plan_batches(const TileLayout& layout, std::span<const uint64_t> row_starts, uint64_t max_segments) {
  if (row_starts.size() != layout.rows().size() + 1) throw Error("internal: row starts for another layout");
  return plan_rows(layout, nullptr, layout.pixel_count(), [&](std::size_t r) { return row_starts[r]; }, max_segments);
}

}  // namespace strata
