#pragma once
#include <cstddef>
#include <cstdint>
#include <span>

#include <glm/vec4.hpp>

#include "segment_lists.hpp"

namespace strata {

// A run of whole tiles processed together by the sorter and compositor: their lists are one contiguous
// range of the frame's lists. Batches are sized from what the scene produced so that each fits the
// device's limits.
struct Batch {
  SegmentLists* lists = nullptr;
  int tile_begin = 0, tile_end = 0;
  std::size_t list_begin = 0, list_end = 0;
  uint64_t segment_begin = 0, segment_end = 0;

  std::size_t list_count() const { return list_end - list_begin; }
  uint64_t segment_count() const { return segment_end - segment_begin; }
};

}  // namespace strata
