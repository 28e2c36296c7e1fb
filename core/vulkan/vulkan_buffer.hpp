#pragma once
#include <cstddef>

#include <vulkan/vulkan.h>

namespace strata {

class VulkanContext;

// A storage buffer in host-visible memory, mapped for its whole life: on lavapipe (one memory type) and on
// GPUs with resizable BAR the host writes device memory directly, so no staging copies are needed.
class Buffer {
 public:
  Buffer() = default;
  // `what` names the buffer in errors, e.g. "bitonic sort buffer".
  Buffer(const VulkanContext& ctx, std::size_t bytes, const char* what);
  ~Buffer();
  Buffer(Buffer&& other) noexcept;
  Buffer& operator=(Buffer&& other) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  std::size_t size() const { return size_; }
  void* data() const { return mapped_; }
  template <class T>
  T* as() const {
    return static_cast<T*>(mapped_);
  }

 private:
  void release();
  VkDevice device_ = VK_NULL_HANDLE;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  void* mapped_ = nullptr;
  std::size_t size_ = 0;
};

// Keeps a buffer at least `bytes` large, reallocating only to grow: per-frame sizes follow the scene
// without a worst-case allocation up front.
void ensure_capacity(const VulkanContext& ctx, Buffer& buffer, std::size_t bytes, const char* what);

}  // namespace strata
