#include "core/vulkan/transfers.hpp"

#include <algorithm>
#include <cstring>

#include "core/vulkan/vulkan_context.hpp"

namespace strata {

namespace {

void barrier(VkCommandBuffer cmd, VkPipelineStageFlags src_stage, VkAccessFlags src, VkPipelineStageFlags dst_stage, VkAccessFlags dst) {
  VkMemoryBarrier b{};
  b.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  b.srcAccessMask = src;
  b.dstAccessMask = dst;
  vkCmdPipelineBarrier(cmd, src_stage, dst_stage, 0, 1, &b, 0, nullptr, 0, nullptr);
}

constexpr VkPipelineStageFlags kKernels = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
constexpr VkAccessFlags kKernelAccess =
    VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;

}  // namespace

void upload(const VulkanContext& ctx, const Buffer& dst, std::size_t offset, const void* src, std::size_t bytes) {
  upload(ctx, dst, offset, bytes, 1,
         [src](void* out, std::size_t at, std::size_t n) { std::memcpy(out, static_cast<const char*>(src) + at, n); });
}

void upload(const VulkanContext& ctx, const Buffer& dst, std::size_t offset, std::size_t bytes, std::size_t unit,
            const std::function<void(void* out, std::size_t at, std::size_t n)>& fill) {
  if (bytes == 0) return;
  WorkCounters w;
  w.host_to_device = bytes;
  ctx.add_work(w);
  if (ctx.memory_mode() == MemoryMode::mapped) {
    fill(static_cast<char*>(dst.data()) + offset, 0, bytes);
    return;
  }
  ctx.with_staging(bytes, [&](const Buffer& staging) {
    // The staging buffer may be left from a smaller upload of another unit.
    const std::size_t piece = std::max(unit, staging.size() / unit * unit);
    for (std::size_t done = 0; done < bytes; done += piece) {
      const std::size_t n = std::min(piece, bytes - done);
      fill(staging.data(), done, n);
      ctx.run([&](VkCommandBuffer cmd) {
        // Earlier kernels and copies finish with `dst` before the copy writes it; later ones see the copy.
        barrier(cmd, kKernels, kKernelAccess, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT);
        const VkBufferCopy region{0, offset + done, n};
        vkCmdCopyBuffer(cmd, staging.handle(), dst.handle(), 1, &region);
        barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, kKernels, kKernelAccess);
      });
    }
  });
}

void download(const VulkanContext& ctx, const Buffer& src, std::size_t offset, void* dst, std::size_t bytes) {
  if (bytes == 0) return;
  WorkCounters w;
  w.device_to_host = bytes;
  ctx.add_work(w);
  if (ctx.memory_mode() == MemoryMode::mapped) {
    std::memcpy(dst, static_cast<const char*>(src.data()) + offset, bytes);
    return;
  }
  ctx.with_staging(bytes, [&](const Buffer& staging) {
    for (std::size_t done = 0; done < bytes; done += staging.size()) {
      const std::size_t n = std::min(staging.size(), bytes - done);
      ctx.run([&](VkCommandBuffer cmd) {
        barrier(cmd, kKernels, kKernelAccess, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
        const VkBufferCopy region{offset + done, 0, n};
        vkCmdCopyBuffer(cmd, src.handle(), staging.handle(), 1, &region);
        barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
      });
      std::memcpy(static_cast<char*>(dst) + done, staging.data(), n);
    }
  });
}

}  // namespace strata
