#include "core/vulkan/device_lists.hpp"

#include <algorithm>
#include <cstring>
#include <vector>

#include "core/error.hpp"
#include "core/list_gather.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

namespace {
// One binding of the segment buffer, one allocation, offsets that fit 32 bits.
uint64_t bindable_segments(const VulkanContext& ctx) {
  return std::min({uint64_t(ctx.limits().maxStorageBufferRange) / sizeof(Segment), ctx.max_allocation() / sizeof(Segment),
                   uint64_t(UINT32_MAX)});
}
}  // namespace

uint64_t DeviceLists::max_segments(const VulkanContext& ctx, uint64_t copies, uint64_t reserved) {
  // What one binding holds, within the kernels' heap (or budget) as it stands; each copy is a buffer of
  // its own, so the binding range bounds each, not their sum.
  const uint64_t available = ctx.kernel_heap_available();
  return std::min(bindable_segments(ctx), (available - std::min(available, reserved)) / (copies * sizeof(Segment)));
}

void DeviceLists::upload(const Batch& b) {
  upload(b, [this](const Buffer& dst, std::size_t bytes, std::size_t unit, const Fill& fill) { strata::upload(ctx_, dst, 0, bytes, unit, fill); });
}

void DeviceLists::upload(const Batch& b, const Copy& copy) {
  reserve(b);
  write_offsets(b, copy);
  // An empty batch (nothing covered) has no segment storage to copy from.
  if (segment_count_ == 0) return;
  if (b.gather) {
    copy(segments_, segment_count_ * sizeof(Segment), sizeof(Segment), [&](void* out, std::size_t at, std::size_t n) {
      b.gather->gather(b.segment_begin + at / sizeof(Segment), n / sizeof(Segment), static_cast<Segment*>(out));
    });
  } else {
    const Segment* from = b.lists->segments.data() + b.segment_begin;
    copy(segments_, segment_count_ * sizeof(Segment), 1,
         [from](void* out, std::size_t at, std::size_t n) { std::memcpy(out, reinterpret_cast<const char*>(from) + at, n); });
  }
}

void DeviceLists::reserve(const Batch& b) {
  // What the heap has left is the allocations' own concern (an error naming the buffer); a batch past a
  // binding is the planner's mistake.
  if (b.segment_count() > bindable_segments(ctx_)) throw Error("internal: batch larger than the device can bind");
  list_count_ = static_cast<uint32_t>(b.list_count());
  segment_count_ = static_cast<uint32_t>(b.segment_count());
  ensure_capacity(ctx_, segments_, segment_count_ * sizeof(Segment), "segment buffer");
  ensure_capacity(ctx_, offsets_, (list_count_ + 1) * sizeof(uint32_t), "list offset buffer");
}

void DeviceLists::prepare(const Batch& b) {
  reserve(b);
  write_offsets(b, [this](const Buffer& dst, std::size_t bytes, std::size_t unit, const Fill& fill) { strata::upload(ctx_, dst, 0, bytes, unit, fill); });
}

void DeviceLists::write_offsets(const Batch& b, const Copy& copy) {
  offsets_host_.resize(b.list_count() + 1);
  for (std::size_t i = 0; i <= b.list_count(); ++i)
    offsets_host_[i] = static_cast<uint32_t>(b.lists->offsets[b.list_begin + i] - b.segment_begin);
  copy(offsets_, offsets_host_.size() * sizeof(uint32_t), 1, [this](void* out, std::size_t at, std::size_t n) {
    std::memcpy(out, reinterpret_cast<const char*>(offsets_host_.data()) + at, n);
  });
}

void DeviceLists::download(const Batch& b) const {
  if (segment_count_ == 0) return;
  strata::download(ctx_, segments_, 0, b.lists->segments.data() + b.segment_begin, segment_count_ * sizeof(Segment));
}

}  // namespace strata
