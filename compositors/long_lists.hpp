#pragma once
// The lists of a batch longer than a window: lavapipe stops a shader invocation's loops after a fixed
// number of iterations (README), so a compositor's first dispatch takes every list's first `window`
// segments and later dispatches go over these lists, by their index in the batch, a window at a time.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/batch.hpp"
#include "core/segment_lists.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_buffer.hpp"

namespace strata {

struct LongLists {
  std::vector<uint32_t> index;
  std::size_t longest = 0;
};

// Finds them and writes their indices into `table`, grown to fit. A batch known to hold none (its
// longest_list) is not walked: its host lists may not be there.
inline LongLists upload_long_lists(const VulkanContext& ctx, Buffer& table, const Batch& batch, std::size_t window) {
  LongLists longs;
  if (batch.longest_list <= window) {
    ensure_capacity(ctx, table, sizeof(uint32_t), "long-list table");
    return longs;
  }
  const SegmentLists& lists = *batch.lists;
  for (std::size_t i = batch.list_begin; i < batch.list_end; ++i)
    if (lists.list_size(i) > window) {
      longs.index.push_back(static_cast<uint32_t>(i - batch.list_begin));
      longs.longest = std::max(longs.longest, lists.list_size(i));
    }
  upload_array<uint32_t>(ctx, table, longs.index, "long-list table");
  return longs;
}

// What a compositor's dispatches read (work counters): the segments of the lists longer than `window`
// (which the first dispatch leaves), or, given `from` (a window's start), those of the window
// [from, from + window) of each such list.
inline uint64_t windowed_segments(const Batch& batch, std::size_t window, std::size_t from = SIZE_MAX) {
  uint64_t n = 0;
  if (batch.longest_list <= window) return n;
  for (std::size_t i = batch.list_begin; i < batch.list_end; ++i) {
    const std::size_t len = batch.lists->list_size(i);
    if (len <= window) continue;
    if (from == SIZE_MAX) n += len;
    else if (len > from) n += std::min(len - from, window);
  }
  return n;
}

}  // namespace strata
