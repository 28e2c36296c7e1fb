#include "core/vulkan/device_lists.hpp"

#include <algorithm>
#include <cstring>

#include "core/error.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

uint64_t DeviceLists::max_segments(const VulkanContext& ctx) {
  // One binding of the segment buffer, and offsets that fit 32 bits.
  return std::min<uint64_t>(ctx.limits().maxStorageBufferRange / sizeof(Segment), UINT32_MAX);
}

void DeviceLists::upload(const Batch& b) {
  if (b.segment_count() > max_segments(ctx_)) throw Error("internal: batch larger than the device can bind");
  list_count_ = static_cast<uint32_t>(b.list_count());
  segment_count_ = static_cast<uint32_t>(b.segment_count());
  ensure_capacity(ctx_, segments_, segment_count_ * sizeof(Segment), "segment buffer");
  ensure_capacity(ctx_, offsets_, (list_count_ + 1) * sizeof(uint32_t), "list offset buffer");
  // An empty batch (nothing covered) has no segment storage: memcpy from null is undefined even for 0 bytes.
  if (segment_count_ > 0)
    std::memcpy(segments_.data(), b.lists->segments.data() + b.segment_begin, segment_count_ * sizeof(Segment));
  uint32_t* off = offsets_.as<uint32_t>();
  for (std::size_t i = 0; i <= b.list_count(); ++i)
    off[i] = static_cast<uint32_t>(b.lists->offsets[b.list_begin + i] - b.segment_begin);
}

void DeviceLists::download(const Batch& b) const {
  if (segment_count_ == 0) return;
  std::memcpy(b.lists->segments.data() + b.segment_begin, segments_.data(), segment_count_ * sizeof(Segment));
}

}  // namespace strata
