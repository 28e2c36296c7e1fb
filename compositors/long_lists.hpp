#pragma once
// The lists of a batch longer than a window: lavapipe stops a shader invocation's loops after a fixed
// number of iterations (README), so a compositor's first dispatch takes every list's first `window`
// segments and later dispatches go over these lists, by their index in the batch, a window at a time.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/batch.hpp"
#include "core/segment_lists.hpp"
#include "core/vulkan/vulkan_buffer.hpp"

namespace strata {

struct LongLists {
  std::vector<uint32_t> index;
  std::size_t longest = 0;
};

// Finds them and writes their indices into `table`, grown to fit.
inline LongLists upload_long_lists(const VulkanContext& ctx, Buffer& table, const Batch& batch, std::size_t window) {
  LongLists longs;
  const SegmentLists& lists = *batch.lists;
  for (std::size_t i = batch.list_begin; i < batch.list_end; ++i)
    if (lists.list_size(i) > window) {
      longs.index.push_back(static_cast<uint32_t>(i - batch.list_begin));
      longs.longest = std::max(longs.longest, lists.list_size(i));
    }
  ensure_capacity(ctx, table, longs.index.size() * sizeof(uint32_t), "long-list table");
  std::copy(longs.index.begin(), longs.index.end(), table.as<uint32_t>());
  return longs;
}

}  // namespace strata
