#include "core/vulkan/vulkan_buffer.hpp"

#include <algorithm>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

Buffer::Buffer(const VulkanContext& ctx, std::size_t bytes, const char* what, BufferRole role)
    : device_(ctx.device()), name_(what) {
  // Vulkan forbids empty buffers; an empty batch still binds something.
  size_ = std::max<std::size_t>(bytes, 16);
  auto mib = [](uint64_t b) { return std::to_string((b + (1 << 20) - 1) >> 20) + " MiB"; };
  if (size_ > ctx.max_allocation())
    throw Error("the " + name_ + " needs " + mib(size_) + ", more than one allocation may hold on this device (" +
                mib(ctx.max_allocation()) + ", maxMemoryAllocationSize)");
  VkBufferCreateInfo bi{};
  bi.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  bi.size = size_;
  bi.usage = role == BufferRole::staging ? VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT
                                         : VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
                                               VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  // Shared by the compute and transfer families where they differ, so no ownership moves between them.
  const std::vector<uint32_t>& families = ctx.sharing_families();
  bi.sharingMode = families.empty() ? VK_SHARING_MODE_EXCLUSIVE : VK_SHARING_MODE_CONCURRENT;
  bi.queueFamilyIndexCount = static_cast<uint32_t>(families.size());
  bi.pQueueFamilyIndices = families.data();
  try {
    vk_check(vkCreateBuffer(device_, &bi, nullptr, &buffer_), ("creating the " + name_).c_str());
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(device_, buffer_, &req);
    VkMemoryAllocateInfo ai{};
    ai.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
    ai.allocationSize = req.size;
    ai.memoryTypeIndex = ctx.memory_type(req.memoryTypeBits, role, name_);
    if (role == BufferRole::kernel) {
      ctx.hold_kernel_bytes(req.size, name_);
      held_by_ = &ctx, held_bytes_ = req.size;
    }
    const VkResult r = vkAllocateMemory(device_, &ai, nullptr, &memory_);
    if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY)
      throw Error("cannot allocate " + mib(req.size) + " for the " + name_ + " (" + to_string(ctx.memory_mode()) + " memory, " +
                  ctx.heap_of(ai.memoryTypeIndex) + "): out of " + (r == VK_ERROR_OUT_OF_DEVICE_MEMORY ? "device" : "host") +
                  " memory; a smaller render.batch_segments or image would fit");
    vk_check(r, ("allocating " + mib(req.size) + " for the " + name_).c_str());
    vk_check(vkBindBufferMemory(device_, buffer_, memory_, 0), "vkBindBufferMemory");
    // In staged mode a kernel's buffer is never mapped, even where the device would allow it (lavapipe
    // has one memory type), so the mode behaves here as it must on a discrete GPU.
    if (role == BufferRole::staging || ctx.memory_mode() == MemoryMode::mapped)
      vk_check(vkMapMemory(device_, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_), "vkMapMemory");
    if (role == BufferRole::kernel && ctx.fills_new_buffers()) ctx.fill_with_ones(buffer_);
  } catch (...) {
    release();
    throw;
  }
}

Buffer::~Buffer() { release(); }

void* Buffer::data() const {
  if (!mapped_) throw Error("internal: the " + name_ + " is device memory the host cannot map (staged mode); copy through transfers.hpp");
  return mapped_;
}

void Buffer::release() {
  if (!device_) return;
  if (memory_) vkFreeMemory(device_, memory_, nullptr);
  if (buffer_) vkDestroyBuffer(device_, buffer_, nullptr);
  if (held_by_) held_by_->drop_kernel_bytes(held_bytes_);
  held_by_ = nullptr, held_bytes_ = 0;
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
    held_by_ = std::exchange(o.held_by_, nullptr);
    held_bytes_ = std::exchange(o.held_bytes_, 0);
    name_ = std::move(o.name_);
  }
  return *this;
}

void ensure_capacity(const VulkanContext& ctx, Buffer& buffer, std::size_t bytes, const char* what, BufferRole role) {
  if (buffer.handle() && buffer.size() >= bytes) return;
  buffer = Buffer();  // free first, so old and new never need to fit in memory together
  buffer = Buffer(ctx, bytes, what, role);
}

}  // namespace strata
