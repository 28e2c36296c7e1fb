#pragma once
#include <cstddef>
#include <string>

#include <vulkan/vulkan.h>

#include "core/vulkan/device_memory.hpp"

namespace strata {

class VulkanContext;

// A buffer and its memory (RAII). Its role and the context's memory mode decide where it lives
// (device_memory.hpp): a kernel's buffer is host-visible and mapped for its whole life in mapped mode,
// device-local and never mapped in staged mode; a staging buffer is host-visible and mapped. The host
// touches a kernel's buffer only through transfers.hpp, which copies in place or through staging as the
// mode asks.
class Buffer {
 public:
  Buffer() = default;
  // `what` names the buffer in errors, e.g. "bitonic sort buffer".
  Buffer(const VulkanContext& ctx, std::size_t bytes, const char* what, BufferRole role = BufferRole::kernel);
  ~Buffer();
  Buffer(Buffer&& other) noexcept;
  Buffer& operator=(Buffer&& other) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  std::size_t size() const { return size_; }
  bool mapped() const { return mapped_ != nullptr; }
  const std::string& name() const { return name_; }
  // The mapped bytes; Error when the buffer is not mapped (a kernel's buffer in staged mode).
  void* data() const;
  template <class T>
  T* as() const {
    return static_cast<T*>(data());
  }

 private:
  void release();
  // A kernel's buffer counts against its context's budget (VulkanContext::hold_kernel_bytes) until freed.
  const VulkanContext* held_by_ = nullptr;
  std::size_t held_bytes_ = 0;
  VkDevice device_ = VK_NULL_HANDLE;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  void* mapped_ = nullptr;
  std::size_t size_ = 0;
  std::string name_;
};

// Keeps a buffer at least `bytes` large, reallocating only to grow: per-frame sizes follow the scene
// without a worst-case allocation up front, and a buffer serves every later batch and frame that fits.
void ensure_capacity(const VulkanContext& ctx, Buffer& buffer, std::size_t bytes, const char* what,
                     BufferRole role = BufferRole::kernel);

}  // namespace strata
