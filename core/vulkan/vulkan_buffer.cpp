#include "core/vulkan/vulkan_buffer.hpp"

#include <string>
#include <utility>

#include "core/error.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

Buffer::Buffer(const VulkanContext& ctx, std::size_t bytes, const char* what) : device_(ctx.device()) {
  // Vulkan forbids empty buffers; an empty batch still binds something.
  size_ = std::max<std::size_t>(bytes, 16);
  VkBufferCreateInfo bi{};
  bi.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  bi.size = size_;
  bi.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  bi.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  const std::string name(what);
  try {
    vk_check(vkCreateBuffer(device_, &bi, nullptr, &buffer_), ("creating the " + name).c_str());
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(device_, buffer_, &req);
    VkMemoryAllocateInfo ai{};
    ai.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
    ai.allocationSize = req.size;
    ai.memoryTypeIndex = ctx.host_visible_memory_type(req.memoryTypeBits);
    vk_check(vkAllocateMemory(device_, &ai, nullptr, &memory_),
             ("allocating " + std::to_string(req.size >> 20) + " MiB for the " + name).c_str());
    vk_check(vkBindBufferMemory(device_, buffer_, memory_, 0), "vkBindBufferMemory");
    vk_check(vkMapMemory(device_, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_), "vkMapMemory");
  } catch (...) {
    release();
    throw;
  }
}

Buffer::~Buffer() { release(); }

void Buffer::release() {
  if (!device_) return;
  if (memory_) vkFreeMemory(device_, memory_, nullptr);
  if (buffer_) vkDestroyBuffer(device_, buffer_, nullptr);
  memory_ = VK_NULL_HANDLE, buffer_ = VK_NULL_HANDLE, mapped_ = nullptr, size_ = 0;
}

Buffer::Buffer(Buffer&& o) noexcept { *this = std::move(o); }

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    release();
    device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    buffer_ = std::exchange(o.buffer_, VK_NULL_HANDLE);
    memory_ = std::exchange(o.memory_, VK_NULL_HANDLE);
    mapped_ = std::exchange(o.mapped_, nullptr);
    size_ = std::exchange(o.size_, 0);
  }
  return *this;
}

void ensure_capacity(const VulkanContext& ctx, Buffer& buffer, std::size_t bytes, const char* what) {
  if (buffer.handle() && buffer.size() >= bytes) return;
  buffer = Buffer();  // free first, so old and new never need to fit in memory together
  buffer = Buffer(ctx, bytes, what);
}

}  // namespace strata
