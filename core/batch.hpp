#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/segment_lists.hpp"

namespace strata {

class DeviceLists;
class ListGather;

// A run of consecutive tile rows processed together by the sorter and compositor — whole tiles where
// they fit — whose lists are one contiguous range of the frame's lists. The pipeline sizes batches
// from what the scene produced so that each fits the device's limits.
struct Batch {
  // Null where the frame's list sizes stayed on the device (every module said it reads none: Sorter's and
  // Compositor's reads_list_sizes()).
  SegmentLists* lists = nullptr;
  std::span<const TileRow> rows;
  std::size_t list_begin = 0, list_end = 0;
  uint64_t segment_begin = 0, segment_end = 0;
  DeviceLists* device = nullptr;  // the same lists on the device, when a module works there
  // Set when the batch's segments are not in `lists` yet and its upload is to gather them (list_gather.hpp).
  const ListGather* gather = nullptr;
  // At least the batch's longest list (the frame's, where the device counted it); SIZE_MAX where unknown.
  std::size_t longest_list = SIZE_MAX;
  // Each of `rows`' longest list, where the device counted them and the host has no lists; else empty.
  std::span<const uint32_t> row_longest;

  std::size_t list_count() const { return list_end - list_begin; }
  uint64_t segment_count() const { return segment_end - segment_begin; }
};

// Splits the frame's rows into batches of at most `max_segments` segments: whole tiles while they fit,
// a tile's rows on their own when the tile alone is too big. Throws Error when one row is too big.
std::vector<Batch> plan_batches(SegmentLists& lists, uint64_t max_segments);
// The same from the layout's rows alone: `row_starts` holds each row's first segment (rows() order), then
// the frame's total; the batches' `lists` are null.
std::vector<Batch> plan_batches(const TileLayout& layout, std::span<const uint64_t> row_starts, uint64_t max_segments);

}  // namespace strata
