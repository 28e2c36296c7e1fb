#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "core/buffer_allocator.hpp"
#include "core/segment.hpp"
#include "core/tile_layout.hpp"

namespace strata {

// The paper's ray-segment buffer: one list per pixel, stored compactly as per-list offsets into one
// segment array. Lists are in the layout's list order (tile by tile), so a tile is one contiguous range.
struct SegmentLists {
  TileLayout layout;
  std::vector<uint64_t> offsets;  // list_count() + 1 entries
  std::vector<Segment, BufferAllocator<Segment>> segments;

  std::size_t list_count() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  std::size_t list_size(std::size_t list) const { return offsets[list + 1] - offsets[list]; }
  std::span<Segment> list(std::size_t i) { return {segments.data() + offsets[i], list_size(i)}; }
  std::span<const Segment> list(std::size_t i) const { return {segments.data() + offsets[i], list_size(i)}; }

  // Count-then-fill: turns per-list counts into offsets and sizes the segment array to fit exactly.
  void allocate(const TileLayout& layout, const std::vector<uint32_t>& counts);
  // The same on `threads` threads (0: all cores), reusing the memory of an earlier frame's lists `spare`.
  void allocate(const TileLayout& layout, std::span<const uint32_t> counts, SegmentLists&& spare, int threads);
  // The offsets alone (`segments` untouched), for lists whose segments live elsewhere (on the device).
  void allocate_offsets(const TileLayout& layout, std::span<const uint32_t> counts, SegmentLists&& spare, int threads);
  // The segments counted, whether or not they are held here.
  uint64_t segment_total() const { return offsets.empty() ? 0 : offsets.back(); }
};

struct ListStats {
  std::size_t segments = 0;
  std::size_t covered_pixels = 0;
  std::size_t longest_list = 0;
};
ListStats list_stats(const SegmentLists& lists);

// Adjacent pairs out of visibility order, summed over all lists (0 exactly when every list is sorted).
std::size_t count_inversions(const SegmentLists& lists);

}  // namespace strata
