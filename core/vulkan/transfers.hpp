#pragma once
// Host ↔ device copies of a kernel's buffer, as the memory mode asks (device_memory.hpp): in mapped mode a
// memcpy in place; in staged mode through the context's staging buffer and copy commands, a piece at a
// time, with the barriers that order them against the kernels before and after. Every byte is counted
// in the context's work counters.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <span>
#include <thread>

#include <vulkan/vulkan.h>

#include "core/vulkan/vulkan_buffer.hpp"

namespace strata {

class VulkanContext;
class DeviceLists;
struct Batch;

// `bytes` from `src` into `dst` at `offset`.
void upload(const VulkanContext& ctx, const Buffer& dst, std::size_t offset, const void* src, std::size_t bytes);
// The same with the data written by `fill(out, at, n)` (bytes [at, at + n) of it, to `out`) straight into
// the mapped buffer or the staging buffer, in pieces of whole `unit`s: a copy that gathers from elsewhere
// is then the only copy.
void upload(const VulkanContext& ctx, const Buffer& dst, std::size_t offset, std::size_t bytes, std::size_t unit,
            const std::function<void(void* out, std::size_t at, std::size_t n)>& fill);
// `bytes` of `src` from `offset` into `dst`.
void download(const VulkanContext& ctx, const Buffer& src, std::size_t offset, void* dst, std::size_t bytes);

// An array into `buffer` from its start, the buffer grown to fit first.
template <class T>
void upload_array(const VulkanContext& ctx, Buffer& buffer, std::span<const T> data, const char* what) {
  ensure_capacity(ctx, buffer, data.size_bytes(), what);
  upload(ctx, buffer, 0, data.data(), data.size_bytes());
}

// One batch's upload on a thread of its own while the device sorts and composites the batch before it
// (render.overlap_uploads): in mapped mode the thread writes the lists in place; in staged mode it fills
// two staging buffers in turn and copies from them on the context's transfer queue (a discrete GPU's copy
// engine where it has one: VulkanContext::transfer), and the batch's first kernel waits on the copies
// with a timeline semaphore. The thread uses neither the context's run() (its command pool and fence), nor
// its staging buffer, nor its work counters, so the batch being computed meanwhile is undisturbed; where
// the transfer queue is the compute queue (lavapipe), its submissions take the queue's lock between the
// kernels'.
class AsyncUpload {
 public:
  explicit AsyncUpload(const VulkanContext& ctx);
  ~AsyncUpload();
  AsyncUpload(const AsyncUpload&) = delete;
  AsyncUpload& operator=(const AsyncUpload&) = delete;

  // Starts uploading `batch` into `lists` (what DeviceLists::upload does, offsets and segments, from the
  // batch's gather where it has one). `lists` must not be in use by the device: the batch it last held is
  // finished.
  void start(DeviceLists& lists, const Batch& batch);
  // Waits for the upload started last and rethrows its error; adds its bytes to the context's work
  // counters (they count in the phase that waits), and makes the context's next run() wait on its copies.
  void finish();
  // Waits for a started upload and drops its outcome (a frame that ends in an error).
  void abandon() noexcept;
  // The staging buffers' bytes (two pieces in flight).
  static constexpr std::size_t kPieceBytes = std::size_t{32} << 20;

 private:
  void copy(const Buffer& dst, std::size_t bytes, std::size_t unit, const std::function<void(void*, std::size_t, std::size_t)>& fill);
  void wait_piece(int k);
  void release() noexcept;

  const VulkanContext& ctx_;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer cmd_[2] = {VK_NULL_HANDLE, VK_NULL_HANDLE};
  VkFence fence_[2] = {VK_NULL_HANDLE, VK_NULL_HANDLE};
  bool in_flight_[2] = {false, false}, submitted_ = false;
  Buffer staging_[2];
  VkSemaphore timeline_ = VK_NULL_HANDLE;
  uint64_t signalled_ = 0;
  int next_ = 0;
  std::thread thread_;
  std::exception_ptr error_;
  uint64_t bytes_ = 0;
};

}  // namespace strata
