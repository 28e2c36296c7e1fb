#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "core/batch.hpp"
#include "core/vulkan/vulkan_buffer.hpp"

namespace strata {

class VulkanContext;

// A batch's lists on the device, laid out as on the host: the segments of the batch, compact and in list
// order, and list_count + 1 offsets relative to the batch's first segment. Buffers are reused from batch
// to batch and frame to frame, and grow only when a batch needs more.
class DeviceLists {
 public:
  explicit DeviceLists(const VulkanContext& ctx) : ctx_(ctx) {}

  // Host → device, in place or through staging as the memory mode asks (transfers.hpp); a batch with a
  // gather is copied from it, not from its host lists.
  void upload(const Batch& batch);
  // The same through `copy`, which writes `bytes` into the start of `dst` from what `fill(out, at, n)`
  // puts at `out` (bytes [at, at + n), whole `unit`s): an upload on another queue (AsyncUpload).
  using Fill = std::function<void(void* out, std::size_t at, std::size_t n)>;
  using Copy = std::function<void(const Buffer& dst, std::size_t bytes, std::size_t unit, const Fill& fill)>;
  void upload(const Batch& batch, const Copy& copy);
  // Device → host: the batch's segments back into its host lists (after a device sort).
  void download(const Batch& batch) const;
  // The batch's offsets on the device and room for its segments, for a kernel to write them (a device
  // projector): no segment crosses from the host.
  void prepare(const Batch& batch);
  // Room for the batch's segments and offsets, nothing written: for lists whose offsets a command copies
  // from another DeviceLists of the same batch.
  void reserve(const Batch& batch);

  const Buffer& segments() const { return segments_; }
  const Buffer& offsets() const { return offsets_; }
  uint32_t list_count() const { return list_count_; }
  uint32_t segment_count() const { return segment_count_; }
  // The largest number of segments one batch may hold on this device: its binding range, its largest
  // allocation and what its heap has left for `copies` buffers of the batch's size (the lists and the two
  // copies a sorter may keep), never a constant; `reserved` bytes of the heap left aside for buffers still
  // to come.
  static uint64_t max_segments(const VulkanContext& ctx, uint64_t copies = 3, uint64_t reserved = 0);

 private:
  const VulkanContext& ctx_;
  Buffer segments_, offsets_;
  void write_offsets(const Batch& batch, const Copy& copy);
  std::vector<uint32_t> offsets_host_;
  uint32_t list_count_ = 0, segment_count_ = 0;
};

}  // namespace strata
